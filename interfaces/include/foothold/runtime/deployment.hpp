// A deployment: which components run, in which processes, with which parameters and topic
// names, at which period. Read from XML (schema: deploy/deployment.xsd).
#pragma once

#include <map>
#include <stdexcept>
#include <string>
#include <vector>

#include "foothold/component.hpp"
#include "foothold/runtime/dds_node.hpp"

namespace foothold::runtime {

/// A deployment error that knows where it is: "file:line: message".
class DeploymentError : public std::runtime_error {
 public:
  DeploymentError(const std::string& file, int line, const std::string& message)
      : std::runtime_error(file + ":" + std::to_string(line) + ": " + message),
        file_(file), line_(line) {}
  const std::string& file() const { return file_; }
  int line() const { return line_; }

 private:
  std::string file_;
  int line_;
};

struct ParameterValue {
  std::string value;
  int line = 0;
};

struct ComponentConfig {
  std::string name;
  std::string plugin;
  int divisor = 1;                                  ///< runs every `divisor` base ticks
  std::map<std::string, ParameterValue> parameters; ///< name -> text value
  std::map<std::string, std::string> remaps;        ///< port -> topic
  std::string process;
  int line = 0;
};

struct ProcessConfig {
  std::string name;
  int priority = 0;             ///< SCHED_FIFO priority (0: do not ask for real-time)
  int cpu = -1;                 ///< pin the loop thread to this CPU (-1: no pinning)
  std::vector<ComponentConfig> components;
  int line = 0;
};

/// Which samples a recording keeps (<record> in the deployment): at most one sample of a
/// topic per `every` ticks (the first, then the first at least `every` ticks later; 0: the
/// topic is not recorded), so dense topics are thinned and sparse ones kept whole. Recording every sample
/// of a 1 kHz walk is about 0.6 GB; the walking deployments keep the plant's state at every
/// tick and thin the controller's large topics.
struct RecordPolicy {
  int every = 1;                              ///< ticks, for topics not listed
  std::map<std::string, int> topic_every;     ///< topic -> ticks (0: not recorded)
  int every_for(const std::string& topic) const {
    auto found = topic_every.find(topic);
    return found == topic_every.end() ? every : found->second;
  }
};

/// <security dir="DIR" create="true|false"/>: every participant of the deployment
/// authenticates (PKI-DH), is access-controlled (signed governance and permissions) and
/// encrypts (AES-GCM-GMAC), with the credentials in DIR (security.hpp). `dir` empty: off.
struct SecurityConfig {
  std::string dir;              ///< relative: to the deployment's root directory
  bool create_missing = false;  ///< create test credentials in DIR when there are none
  int line = 0;
};

/// How a lockstep edge between two processes of one machine carries its samples.
enum class LockstepLink {
  shared_memory,   ///< a ring in shared memory with a futex hand-off (lockstep_ring.hpp)
  dds              ///< Fast DDS, like every other edge
};

struct Deployment {
  std::string file;             ///< where it was read from ("" if built in code)
  std::string name;
  double period = 0.001;        ///< base period, s
  RunMode mode = RunMode::lockstep;
  double duration = 0.0;        ///< simulated s (0: until stopped)
  int domain = 0;
  Transport transport = Transport::localhost;
  double lockstep_timeout = 10.0;   ///< s of wall time a lockstep input may be waited for
  /// Lockstep edges between processes: a shared-memory ring (not with transport lan or
  /// security, nor for a topic that some reader reads unsynchronised), or DDS.
  LockstepLink lockstep_link = LockstepLink::shared_memory;
  /// s a lockstep reader spins on its ring before it sleeps on the futex.
  double lockstep_spin = kDefaultLockstepSpin;
  static constexpr double kDefaultLockstepSpin = 0.0005;
  bool statistics = false;      ///< publish Fast DDS statistics topics (Fast DDS Monitor)
  /// Heed stop/swap requests from tools on the domain (false: only from the deployment's own
  /// executors). Not authentication: see docs/deployments.md on open domains.
  bool accept_requests = true;
  std::string root_directory;   ///< relative parameter paths resolve against it
  std::vector<ProcessConfig> processes;
  RecordPolicy record;
  SecurityConfig security;

  const ComponentConfig* find_component(const std::string& name) const;
  ComponentConfig* find_component(const std::string& name);
  const ProcessConfig* find_process(const std::string& name) const;
  /// Number of ticks to run (0: until stopped).
  std::uint64_t tick_count() const;
};

/// What the command line changes in a deployment: `--set NAME=VALUE`, the value of an
/// `<arg name="NAME">` (used as `$(NAME)` by parameters and plugin names), or of a
/// component's parameter (NAME = COMPONENT.PARAMETER); `--isolate NAME`, a component run in
/// a process of its own.
struct DeploymentOverrides {
  std::map<std::string, std::string> args;
  std::map<std::string, std::string> parameters;   ///< "component.parameter" -> value
  /// Components moved to a <process> of their own, named after them (`--isolate NAME`).
  std::vector<std::string> isolate;
  /// "lockstep" or "realtime" instead of the file's mode (`--mode`); empty: the file's.
  std::string mode;
  /// "localhost", "shm" or "lan" instead of the file's transport (`--transport`); empty: the file's.
  std::string transport;
  /// "shared_memory" or "dds" instead of the file's lockstep_link (`--lockstep-link`).
  std::string lockstep_link;
  /// Sorts "NAME=VALUE" into args or parameters; throws std::invalid_argument when malformed.
  void add(const std::string& assignment);
};

/// Parses and validates a deployment file. Throws DeploymentError (file:line and what was
/// expected) on malformed XML, unknown elements or attributes, bad values, duplicate names,
/// and overrides of args or components the file does not have.
Deployment load_deployment(const std::string& path, const DeploymentOverrides& overrides = {});
/// The same, from text (`file_name` is used in messages).
Deployment parse_deployment(const std::string& xml, const std::string& file_name,
                            const std::string& root_directory,
                            const DeploymentOverrides& overrides = {});

}  // namespace foothold::runtime
