// The fixed-period executor: runs the components of one process (or of the whole deployment)
// in data-flow order on one thread, wired through topic channels, with DDS where a topic
// crosses a process boundary or is watched from outside.
//
// Tick k (simulated time k * period):
//   1. requests due at k are applied (component swap, stop);
//   2. for each component due at k (k % divisor == 0), in data-flow order: its inputs are
//      selected (the newest sample with tick <= k - delay; in lockstep a remote input is
//      waited for until the sample of exactly the expected tick arrives), update() runs and
//      its publications go to local readers and, when a DDS reader is matched, to DDS;
//   3. realtime only: sleep until the next absolute deadline (CLOCK_MONOTONIC). A tick that
//      ends after the following deadline is an overrun: the missed deadlines are skipped (no
//      burst of catch-up ticks) and counted; the tick index still advances by one, so
//      simulated time stays tick * period.
#pragma once

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "foothold/component.hpp"
#include "foothold/runtime/channel.hpp"
#include "foothold/runtime/clock.hpp"
#include "foothold/runtime/dds_node.hpp"
#include "foothold/runtime/deployment.hpp"
#include "foothold/runtime/plugin_loader.hpp"
#include "foothold/runtime/recorder.hpp"
#include "foothold/runtime/statistics.hpp"

namespace foothold::runtime {

/// Builds a component in code instead of loading a plugin (tests, embedding).
using ComponentFactory = std::function<std::unique_ptr<Component>()>;

struct ExecutorOptions {
  /// The <process> to run; empty: every component of the deployment in this one executor.
  std::string process;
  /// Plugins provided in code, by plugin name; looked up before dlopen.
  std::map<std::string, ComponentFactory> builtin_plugins;
  /// Extra plugin folders (searched after $FOOTHOLD_PLUGIN_PATH).
  std::vector<std::string> plugin_dirs;
  /// Time source (default: CLOCK_MONOTONIC).
  std::shared_ptr<Clock> clock;
  /// Record every sample published in this executor to this MCAP file (recording.hpp). The
  /// file is created in setup() (an unwritable path fails there) and complete when the first
  /// run() returns.
  std::string record_path;
  /// Record every sample, ignoring the deployment's <record> policy.
  bool record_all = false;
  /// Called once the recording's channels are declared, before its first sample: adds
  /// derived channels (the `foothold` command adds Foxglove's scene topics).
  std::function<void(Recorder&, const Deployment&)> on_recording_open;
  /// Publish DDS at all (false: a purely in-process run, e.g. in benchmarks).
  bool use_dds = true;
  /// Seconds between two ComponentStatus publications (wall time).
  double status_interval = 0.5;
  /// Ticks to run per run() call; overrides the deployment's duration when non-zero.
  std::uint64_t max_ticks = 0;
  /// Print lifecycle notices on stderr.
  bool verbose = true;
  /// Called right before (true) and after (false) every update(), with the component name;
  /// for instrumentation such as the allocation test. Leave empty in production.
  std::function<void(const std::string& component, bool before)> update_observer;
};

/// Per-component figures, as published on foothold/status.
struct ComponentReport {
  std::string name;
  std::string plugin;
  LifecycleState state = LifecycleState::unconfigured;
  int divisor = 1;
  std::uint64_t updates = 0;
  std::uint64_t errors = 0;
  std::uint64_t rejected_samples = 0;   ///< dropped on its DDS inputs (sample_check.hpp)
  /// Realtime inputs from another process: samples that arrived but were not used because a
  /// newer one arrived before the same update (a late tick here or a burst there).
  std::uint64_t superseded_samples = 0;
  /// Inputs from another process: samples their writers wrote that never reached this process
  /// (gaps in the writers' sequence numbers).
  std::uint64_t lost_samples = 0;
  /// Realtime inputs from another process: the age of the sample each update used, from its
  /// writer's write to the update (wall clock; ticks = age / period).
  struct InputAge {
    std::string topic;
    std::uint64_t samples = 0;
    double p50 = 0, p99 = 0, max = 0;   // s
  };
  std::vector<InputAge> input_ages;
  double update_p50 = 0, update_p99 = 0, update_max = 0;  // s
  std::string message;
};

struct RunResult {
  std::uint64_t ticks = 0;              ///< ticks executed
  std::uint64_t overruns = 0;           ///< ticks that ended after the next deadline
  std::uint64_t missed_deadlines = 0;   ///< deadlines skipped because of overruns
  DurationHistogram period_error;       ///< |actual start - deadline| per tick (realtime)
  std::string stopped_by;               ///< "duration", "component NAME", "request", "signal"
  std::string verdict;                  ///< message of the component that stopped the run
  bool failed = false;                  ///< a lockstep wait timed out or a component failed
  std::string failure;
};

class Executor {
 public:
  Executor(Deployment deployment, ExecutorOptions options = {});
  ~Executor();
  Executor(const Executor&) = delete;
  Executor& operator=(const Executor&) = delete;

  /// Loads, declares, wires, configures and activates. Throws DeploymentError (file:line)
  /// or std::runtime_error with what went wrong and where.
  void setup();
  /// Runs until the duration, a stop request, a component's stop or `stop()`; with
  /// ExecutorOptions::max_ticks, that many ticks. A second call continues from the tick the
  /// previous one stopped at (stepping a simulation, benchmarks).
  RunResult run();
  /// Thread-safe: ends the run after the current tick.
  void stop();
  /// Deactivates and cleans up every component (recorders write their files here). Idempotent;
  /// the destructor calls it before it lets DDS go. Call it first when the DDS teardown that
  /// follows must be bounded in time (see `foothold run`).
  void shutdown();

  /// Prepares a swap of `component` to `plugin` off the loop, to take effect at tick
  /// `at_tick` (0: the next tick boundary). Blocks until applied or refused; returns the
  /// reply (accepted, applied tick, message). Thread-safe; also reachable over DDS
  /// (foothold/request) with `foothold swap`.
  msg::ExecutorReply swap(const std::string& component, const std::string& plugin,
                          std::uint64_t at_tick = 0);

  std::vector<ComponentReport> reports() const;
  const Deployment& deployment() const { return deployment_; }
  /// Bytes the recording has written so far (0 when not recording).
  std::uint64_t recording_bytes() const { return recorder_ ? recorder_->bytes_written() : 0; }
  /// Components of this executor in execution order.
  std::vector<std::string> execution_order() const;
  /// Current tick (the one running or the next one).
  std::uint64_t current_tick() const { return tick_.load(); }
  std::uint64_t overruns() const { return overruns_.load(); }

 private:
  struct BoundInput;
  struct BoundOutput;
  struct Instance;
  struct PendingSwap;

  ComponentHandle instantiate(const std::string& plugin);
  void build_graph();
  void bind_ports(Instance& instance);
  void configure_instance(Instance& instance, const ComponentConfig& config,
                          bool ignore_unknown_parameters, std::string* notes);
  void wait_for_peers();
  bool gather_inputs(Instance& instance, std::uint64_t tick);
  void count_rejections(Instance& instance, BoundInput& input);
  void count_losses(Instance& instance, BoundInput& input, std::uint64_t arrivals);
  void publish_outputs(Instance& instance);
  void apply_due_swap(std::uint64_t tick);
  void service_loop();
  void handle_request(const msg::ExecutorRequest& request);
  void publish_status();
  /// Reader side of a lockstep ring: attaches to the one its matched writer made, else says
  /// what is missing.
  void attach_lockstep_ring(Channel& channel, std::string& missing);
  /// Writer side: the newest sample into the ring, waiting while a reader is behind.
  void write_to_lockstep_ring(Channel& channel);
  void on_peer_event(const std::string& topic, const std::string& what);
  void notice(const std::string& text) const;
  void fail(RunResult& result, const std::string& why);
  void broadcast_stop(std::uint64_t at_tick);

  Deployment deployment_;
  ExecutorOptions options_;
  std::string process_label_;
  std::shared_ptr<Clock> clock_;
  PluginLoader loader_;
  std::unique_ptr<DdsNode> dds_;

  std::map<std::string, std::unique_ptr<Channel>> channels_;     // topic -> channel
  std::vector<std::unique_ptr<Instance>> instances_;             // execution order
  std::map<std::string, std::uint64_t> writer_divisor_;          // topic -> writer's divisor
  std::map<std::string, std::string> writer_process_;            // topic -> writer's process
  std::map<std::string, std::vector<std::string>> remote_reader_processes_;  // topic -> procs
  /// Topics whose cross-process edge is a lockstep ring -> readers' processes on it.
  std::map<std::string, int> ring_topics_;
  std::vector<std::string> external_inputs_;                     // topics with no writer

  // Loop <-> other threads.
  std::atomic<bool> stop_requested_{false};
  std::atomic<std::uint64_t> stop_at_tick_{~0ull};
  std::atomic<std::uint64_t> tick_{0};
  std::uint64_t next_tick_ = 0;
  std::atomic<std::uint64_t> overruns_{0};
  std::atomic<bool> running_{false};
  std::mutex data_mutex_;                 // signalled when DDS samples arrive
  std::condition_variable data_arrived_;
  std::mutex peer_mutex_;
  std::map<std::string, std::string> lost_peers_;   // topic -> what happened
  mutable std::mutex stats_mutex_;        // guards Instance statistics and handles
  std::mutex swap_mutex_;
  std::condition_variable swap_done_;
  std::unique_ptr<PendingSwap> pending_swap_;
  std::atomic<std::uint64_t> scheduled_swap_tick_{0};   // the pending swap's tick, 0: none or "next"
  std::vector<ComponentHandle> retired_;

  // Service thread: requests, status.
  std::thread service_thread_;
  std::atomic<bool> service_running_{false};
  std::mutex request_mutex_;
  std::vector<msg::ExecutorRequest> requests_;
  void* status_writer_ = nullptr;
  void* reply_writer_ = nullptr;
  void* request_reader_ = nullptr;
  void* request_writer_ = nullptr;
  std::unique_ptr<void, void (*)(void*)> request_listener_{nullptr, nullptr};

  // Realtime start across processes: tick 0 at one instant agreed with the deployment's
  // other executors (or the running ones' tick grid, for a process that joins late).
  void agree_start();
  void announce_start(std::int64_t unix_ns, const char* state);
  bool has_agreed_start_ = false;
  std::int64_t agreed_start_unix_ns_ = 0;

  // Recording (MCAP, see recording.hpp).
  void open_recording_file();
  std::string peer_client_name() const;   // the client name of this executor's own requests
  void record(Channel& channel, BoundOutput& output);
  std::unique_ptr<Recorder> recorder_;
};

}  // namespace foothold::runtime
