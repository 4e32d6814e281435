// The `foothold` command: run and launch deployments, swap components at runtime, and look
// at a running system through DDS (topics, echo, components). `foothold help` lists it all.
#include <signal.h>
#include <sys/prctl.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <iostream>
#include <map>
#include <optional>
#include <mutex>
#include <random>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/DomainParticipantListener.hpp>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/rtps/builtin/data/ReaderProxyData.h>
#include <fastdds/rtps/builtin/data/WriterProxyData.h>

#include "foothold/messages.hpp"
#include "foothold/runtime/executor.hpp"
#include "foothold/runtime/security.hpp"
#include "foothold/runtime/sample_printer.hpp"
#include "foxglove_tap.hpp"
#include "describe_command.hpp"
#include "campaign.hpp"
#include "record_commands.hpp"

#ifdef FOOTHOLD_WITH_HQP
#include <fstream>
#include <sstream>

#include "foothold/hqp/cascade.hpp"
#include "foothold/hqp/hcod.hpp"
#include "hqp_json.hpp"
#endif

namespace fdds = eprosima::fastdds::dds;
using namespace foothold;
using namespace foothold::runtime;

namespace {

std::atomic<Executor*> g_executor{nullptr};
std::atomic<bool> g_interrupted{false};

void on_signal(int signal_number) {
  g_interrupted = true;
  if (Executor* executor = g_executor.load()) {
    executor->stop();   // a running loop ends at its next tick, and reports
    return;
  }
  // Outside the loop (loading, configuring, tearing down) nothing would see the flag: end
  // the process as the signal's default would (async-signal-safe).
  ::signal(signal_number, SIG_DFL);
  ::raise(signal_number);
}

/// Exit codes of run, launch and check (also in the README).
constexpr int kExitCompleted = 0;   // the run ended by its duration or a stop request
constexpr int kExitError = 1;       // a component failed, a file was bad, a process died...
constexpr int kExitUsage = 2;       // a wrong command line
constexpr int kExitVerdict = 3;     // a component ended the run with a verdict (a fall)
constexpr int kExitInterrupted = 130;

/// One entry per command: its synopsis and what it does (`foothold CMD --help`).
struct CommandHelp {
  const char* name;
  const char* text;
  bool dds_tool;   // takes the common DDS options
};
const CommandHelp kCommands[] = {
    {"run", "run [--process NAME] [--record FILE.mcap [--record-all]] [--ticks N] [--quiet]\n"
            "      [--no-progress] [--set NAME=VALUE]... [--isolate C1,C2] [--mode lockstep|realtime]\n"
            "      [--transport localhost|shm|lan] [--lockstep-link shared_memory|dds]\n"
            "      [--domain N] DEPLOYMENT.xml\n"
            "      run a deployment (all its processes in this one executor, or one of them);\n"
            "      --set overrides an <arg> of the deployment or a COMPONENT.PARAMETER;\n"
            "      --isolate moves components to processes of their own (named after them);\n"
            "      --mode, --transport and --lockstep-link replace the file's (lan: processes on\n"
            "      other machines; dds: lockstep edges between processes through DDS)", false},
    {"launch", "launch [--record-dir DIR] [--quiet] [--set NAME=VALUE]... [--isolate C1,C2]\n"
               "      [--mode lockstep|realtime] [--transport localhost|shm|lan]\n"
               "      [--lockstep-link shared_memory|dds] DEPLOYMENT.xml\n"
               "      one executor process per <process>, started and stopped together", false},
    {"check", "check DEPLOYMENT.xml        validate a deployment (parse, load plugins, wire)", false},
    {"describe", "describe [--markdown] [PLUGIN...]\n"
                 "                              the plugins found; a plugin's ports and parameters\n"
                 "                              (type, default, range, meaning), as text or Markdown", false},
    {"campaign", "campaign [--jobs N] [--csv FILE] [--set NAME=VALUES]... DEPLOYMENT.xml\n"
                 "      run a deployment once per value of the swept --set (a..b, or v1,v2,...;\n"
                 "      several swept sets go together), N runs at a time (default 2): progress,\n"
                 "      a table (result, end time, cause of a fall, CoM RMS, worst solver update)\n"
                 "      and the success rate; the table as CSV (default campaign.csv)", false},
    {"swap", "swap [--at-tick N] [--wait S] COMPONENT PLUGIN\n"
             "      replace a running component's implementation between two ticks", true},
    {"stop", "stop [--wait S]             stop every executor on the domain", true},
    {"topics", "topics [--wait S]           topics, types, writers and readers seen through DDS", true},
    {"echo", "echo [--count N] [--wait S] TOPIC\n"
             "                              print the samples of a topic (any foothold type)", true},
    {"components", "components [--wait S]       per component: plugin, state, period, update times", true},
    {"walk", "walk [--forward V] [--lateral V] [--yaw-rate W] [--stop] [--topic T] [--wait S]\n"
             "                              send a walking command (m/s, rad/s) to a running\n"
             "                              deployment; --stop brings the robot back to standing", true},
    {"record", "record info FILE.mcap       channels, counts, duration of a recording\n"
               "  record diff [--ignore TOPIC,...] A B\n"
               "                              first topic and tick where two recordings differ", false},
    {"view", "view [-o PAGE.html] [--every N] FILE.mcap\n"
             "                              write a self-contained 3D replay page of a recording", false},
    {"security", "security init DEPLOYMENT.xml DIR\n"
                 "                              create a CA, one identity per process and one for\n"
                 "                              the tools, and the signed DDS Security documents", false},
    {"hqp", "hqp solve [--solver NAME] FILE.json\n"
            "                              solve a hierarchical QP from a JSON file, print JSON", false},
};
const char* const kCommonHelp =
    "common options: --domain N (default 0), --transport localhost|shm|lan (default\n"
    "localhost), --security DIR (join a secured deployment with DIR's 'tools' identity).\n"
    "Plugins are searched in $FOOTHOLD_PLUGIN_PATH, then beside the runtime library (the build\n"
    "folder, or <prefix>/lib/foothold/plugins when installed); `foothold describe` lists them.";
const char* const kExitHelp =
    "exit codes (run, launch, check): 0 completed, 1 error, 2 wrong command line, 3 a\n"
    "component ended the run with a verdict (a fall), 130 interrupted.";

void usage() {
  std::puts("usage: foothold COMMAND [options]\n");
  for (const auto& command : kCommands) std::printf("  %s\n", command.text);
  std::printf("\n%s\n%s\n", kCommonHelp, kExitHelp);
}

/// `foothold CMD --help`: that command's usage; false when CMD is not a command.
bool command_usage(const std::string& name) {
  for (const auto& command : kCommands) {
    if (name != command.name) continue;
    std::printf("usage: foothold %s\n", command.text);
    if (command.dds_tool) std::printf("\n%s\n", kCommonHelp);
    if (name == "run" || name == "launch" || name == "check") std::printf("\n%s\n", kExitHelp);
    return true;
  }
  return false;
}

struct Args {
  std::vector<std::string> positional;
  std::vector<std::string> sets;   // --set NAME=VALUE, repeatable
  std::map<std::string, std::string> options;
  std::set<std::string> flags;

  std::string option(const std::string& name, const std::string& fallback) const {
    auto found = options.find(name);
    return found == options.end() ? fallback : found->second;
  }
  double number(const std::string& name, double fallback) const {
    auto found = options.find(name);
    if (found == options.end()) return fallback;
    char* end = nullptr;
    const double value = std::strtod(found->second.c_str(), &end);
    if (*end != '\0') throw std::invalid_argument("--" + name + ": expected a number, got '" +
                                                  found->second + "'");
    return value;
  }
};

Args parse_args(int argc, char** argv, int first, const std::set<std::string>& with_value,
                const std::set<std::string>& flags) {
  Args args;
  for (int i = first; i < argc; ++i) {
    std::string word = argv[i];
    if (word.rfind("--", 0) == 0) {
      const std::string name = word.substr(2);
      if (name == "set" && with_value.count(name)) {
        if (i + 1 >= argc) throw std::invalid_argument("--set needs NAME=VALUE");
        args.sets.push_back(argv[++i]);
      } else if (with_value.count(name)) {
        if (i + 1 >= argc) throw std::invalid_argument(word + " needs a value");
        args.options[name] = argv[++i];
      } else if (flags.count(name)) {
        args.flags.insert(name);
      } else {
        throw std::invalid_argument("unknown option " + word);
      }
    } else {
      args.positional.push_back(word);
    }
  }
  return args;
}

const std::set<std::string> kCommonOptions = {"domain", "transport", "security"};

std::set<std::string> with_common(std::set<std::string> options) {
  options.insert(kCommonOptions.begin(), kCommonOptions.end());
  return options;
}

std::unique_ptr<DdsNode> tool_node(const Args& args, const std::string& name) {
  std::optional<SecurityIdentity> identity;
  if (args.options.count("security")) identity = security_identity(args.option("security", ""), "tools");
  return std::make_unique<DdsNode>(static_cast<int>(args.number("domain", 0)),
                                   parse_transport(args.option("transport", "localhost")),
                                   "foothold-tool/" + name, false, identity ? &*identity : nullptr);
}

int command_security(const Args& args) {
  if (args.positional.size() != 3 || args.positional[0] != "init")
    throw std::invalid_argument("usage: foothold security init DEPLOYMENT.xml DIR");
  const Deployment deployment = load_deployment(args.positional[1]);
  const std::string& dir = args.positional[2];
  create_security_credentials(deployment, dir);
  std::printf("security: CA, governance and the identities");
  for (const auto& name : security_identities(deployment)) std::printf(" '%s'", name.c_str());
  std::printf(" of domain %d in %s\n", deployment.domain, dir.c_str());
  return 0;
}

int print_result(const RunResult& result, const Executor& executor) {
  std::fprintf(stderr, "run: %llu ticks (%.3f s simulated), stopped by %s",
               static_cast<unsigned long long>(result.ticks),
               static_cast<double>(result.ticks) * executor.deployment().period,
               result.stopped_by.c_str());
  if (executor.deployment().mode == RunMode::realtime)
    std::fprintf(stderr, ", %llu overruns, period error p50 %.1f us p99 %.1f us max %.1f us",
                 static_cast<unsigned long long>(result.overruns),
                 result.period_error.quantile(0.5) * 1e6,
                 result.period_error.quantile(0.99) * 1e6, result.period_error.max() * 1e6);
  std::fprintf(stderr, "\n");
  if (!result.verdict.empty()) std::fprintf(stderr, "verdict: %s\n", result.verdict.c_str());
  for (const auto& report : executor.reports()) {
    char inputs[128] = "";
    if (report.rejected_samples || report.superseded_samples || report.lost_samples)
      std::snprintf(inputs, sizeof inputs, "  inputs: %llu rejected, %llu superseded, %llu lost",
                    static_cast<unsigned long long>(report.rejected_samples),
                    static_cast<unsigned long long>(report.superseded_samples),
                    static_cast<unsigned long long>(report.lost_samples));
    std::fprintf(stderr, "  %-16s %-24s %-8s updates %-8llu p50 %7.1f us  p99 %7.1f us  max %7.1f us%s%s%s\n",
                 report.name.c_str(), report.plugin.c_str(), to_string(report.state),
                 static_cast<unsigned long long>(report.updates), report.update_p50 * 1e6,
                 report.update_p99 * 1e6, report.update_max * 1e6, inputs,
                 report.message.empty() ? "" : "  ", report.message.c_str());
    const double period = executor.deployment().period;
    for (const auto& age : report.input_ages)
      std::fprintf(stderr, "    %-14s age of the sample used: p50 %7.1f us p99 %7.1f us max %8.1f us "
                   "(%.1f, %.1f, %.1f ticks; %llu updates)\n", age.topic.c_str(), age.p50 * 1e6,
                   age.p99 * 1e6, age.max * 1e6, age.p50 / period, age.p99 / period, age.max / period,
                   static_cast<unsigned long long>(age.samples));
  }
  if (result.failed) {
    std::fprintf(stderr, "FAILED: %s\n", result.failure.c_str());
    return kExitError;
  }
  // A verdict (a fall) is not an error of the software, but a script must tell it from a
  // walk that completed.
  if (!result.verdict.empty()) return kExitVerdict;
  return kExitCompleted;
}

/// Fast DDS 2.9 can deadlock while it deletes a participant that publishes statistics. Caught
/// here with gdb (about once in 25 runs of system.dds_tools): the deleting thread waits for the
/// receiver lock in MessageReceiver::removeEndpoint, while a reception thread that holds it
/// waits, inside DataWriterImpl::write, for the lock of the statistics writer it publishes a
/// network-latency sample on. When the teardown starts, the run is reported and every
/// component has written its files, so a teardown that has not finished within 2 s ends the
/// process with the run's exit code instead of hanging it and its launcher.
void end_if_dds_teardown_hangs(int exit_code) {
  std::thread([exit_code] {
    std::this_thread::sleep_for(std::chrono::seconds(2));
    std::fprintf(stderr, "notice: the DDS teardown did not finish within 2 s (a known Fast DDS "
                         "2.9 deadlock with statistics on); ending the process\n");
    std::fflush(nullptr);
    _exit(exit_code);
  }).detach();
}

/// One live line on a terminal while a run goes on: simulated time of the duration, real-time
/// factor, time left, the recording's size. Only when stderr is a terminal and not --quiet.
class ProgressLine {
 public:
  ProgressLine(const Executor& executor, std::uint64_t max_ticks, bool verbose) : executor_(executor) {
    const std::uint64_t first = executor.current_tick();
    end_tick_ = max_ticks ? first + max_ticks : executor.deployment().tick_count();
    if (!verbose || !isatty(STDERR_FILENO) || end_tick_ == 0) return;
    thread_ = std::thread([this, first] { loop(first); });
  }
  ~ProgressLine() { finish(); }
  void finish() {
    if (!thread_.joinable()) return;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      done_ = true;
    }
    wake_.notify_all();
    thread_.join();
    std::fprintf(stderr, "\r\033[K");
  }

 private:
  void loop(std::uint64_t first) {
    const double period = executor_.deployment().period;
    const auto start = std::chrono::steady_clock::now();
    std::unique_lock<std::mutex> lock(mutex_);
    while (!wake_.wait_for(lock, std::chrono::milliseconds(500), [this] { return done_; })) {
      const std::uint64_t tick = executor_.current_tick();
      const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      const double simulated = static_cast<double>(tick - first) * period;
      const double factor = wall > 0 ? simulated / wall : 0.0;
      const double left = factor > 0 ? static_cast<double>(end_tick_ - std::min(tick, end_tick_)) * period / factor : 0.0;
      char line[160];
      std::snprintf(line, sizeof line, "\r\033[K  %.1f / %.1f s simulated  %.2fx real time  %.0f s left",
                    static_cast<double>(tick) * period, static_cast<double>(end_tick_) * period, factor, left);
      std::string text = line;
      if (const std::uint64_t bytes = executor_.recording_bytes())
        text += "  recording " + std::to_string(bytes / 1000000) + "." + std::to_string(bytes / 100000 % 10) + " MB";
      std::fputs(text.c_str(), stderr);
      std::fflush(stderr);
    }
  }

  const Executor& executor_;
  std::uint64_t end_tick_ = 0;
  std::thread thread_;
  std::mutex mutex_;
  std::condition_variable wake_;
  bool done_ = false;
};

DeploymentOverrides overrides_of(const Args& args) {
  DeploymentOverrides overrides;
  overrides.mode = args.option("mode", "");
  overrides.transport = args.option("transport", "");
  overrides.lockstep_link = args.option("lockstep-link", "");
  for (const auto& assignment : args.sets) overrides.add(assignment);
  std::stringstream isolated(args.option("isolate", ""));
  for (std::string name; std::getline(isolated, name, ',');)
    if (!name.empty()) overrides.isolate.push_back(name);
  return overrides;
}

int command_run(const Args& args, bool check_only) {
  if (args.positional.size() != 1) throw std::invalid_argument("run needs one deployment file");
  Deployment deployment = load_deployment(args.positional[0], overrides_of(args));
  if (args.options.count("domain")) deployment.domain = static_cast<int>(args.number("domain", 0));
  ExecutorOptions options;
  options.process = args.option("process", "");
  options.record_path = args.option("record", "");
  options.record_all = args.flags.count("record-all") > 0;
  options.on_recording_open = tools::add_foxglove_channels;
  options.max_ticks = static_cast<std::uint64_t>(args.number("ticks", 0));
  options.verbose = !args.flags.count("quiet");
  Executor executor(std::move(deployment), options);
  executor.setup();
  if (check_only) {
    std::printf("%s: valid; execution order:", args.positional[0].c_str());
    for (const auto& name : executor.execution_order()) std::printf(" %s", name.c_str());
    std::printf("\n");
    return 0;
  }
  g_executor = &executor;
  ProgressLine progress(executor, options.max_ticks, options.verbose && !args.flags.count("no-progress"));
  const RunResult result = executor.run();
  progress.finish();
  g_executor = nullptr;
  int exit_code = print_result(result, executor);
  if (exit_code == kExitCompleted && g_interrupted) exit_code = kExitInterrupted;
  executor.shutdown();
  end_if_dds_teardown_hangs(exit_code);
  return exit_code;
}

int command_launch(const Args& args, const char* self) {
  if (args.positional.size() != 1)
    throw std::invalid_argument("launch needs one deployment file");
  const Deployment deployment = load_deployment(args.positional[0], overrides_of(args));
  const std::string record_dir = args.option("record-dir", "");
  if (!record_dir.empty()) {
    // Every process records into the folder: make it now, and fail before any process starts.
    std::string partial;
    for (std::size_t at = 0; at != std::string::npos;) {
      at = record_dir.find('/', at + 1);
      partial = record_dir.substr(0, at);
      if (!partial.empty()) ::mkdir(partial.c_str(), 0755);
    }
    if (::access(record_dir.c_str(), W_OK | X_OK) != 0)
      throw std::runtime_error("--record-dir '" + record_dir + "': cannot write there: " +
                               std::strerror(errno));
  }
  // Before any process starts, so that they do not each make a CA of their own.
  if (create_missing_security_credentials(deployment))
    std::fprintf(stderr, "security: no credentials in %s: created test credentials there\n",
                 security_directory(deployment).c_str());
  std::map<pid_t, std::string> children;
  for (const auto& process : deployment.processes) {
    std::vector<std::string> words = {self, "run", "--process", process.name};
    if (!record_dir.empty()) {
      words.push_back("--record");
      words.push_back(record_dir + "/" + process.name + ".mcap");
    }
    if (args.flags.count("quiet")) words.push_back("--quiet");
    for (const auto& assignment : args.sets) {
      words.push_back("--set");
      words.push_back(assignment);
    }
    for (const char* option : {"isolate", "mode", "transport", "lockstep-link"})
      if (args.options.count(option)) {
        words.push_back(std::string("--") + option);
        words.push_back(args.option(option, ""));
      }
    words.push_back("--no-progress");   // one terminal, several processes: no live lines
    words.push_back(args.positional[0]);
    const pid_t pid = fork();
    if (pid < 0) throw std::runtime_error("launch: fork failed");
    if (pid == 0) {
      // No orphans: a child dies with the launcher.
      prctl(PR_SET_PDEATHSIG, SIGTERM);
      if (getppid() == 1) _exit(1);
      std::vector<char*> argv;
      for (auto& w : words) argv.push_back(w.data());
      argv.push_back(nullptr);
      execv("/proc/self/exe", argv.data());
      std::perror("launch: exec");
      _exit(127);
    }
    children[pid] = process.name;
  }
  int exit_code = 0;
  bool terminating = false;
  auto terminate_all = [&](int signal_number) {
    for (const auto& [pid, name] : children) kill(pid, signal_number);
  };
  auto kill_deadline = std::chrono::steady_clock::time_point::max();
  while (!children.empty()) {
    int status = 0;
    const pid_t pid = waitpid(-1, &status, WNOHANG);
    if (pid > 0) {
      const std::string name = children[pid];
      children.erase(pid);
      // A verdict ends the run everywhere through DDS (the other processes stop on their own).
      if (WIFEXITED(status) && WEXITSTATUS(status) == kExitVerdict) {
        if (exit_code == 0) exit_code = kExitVerdict;
        continue;
      }
      const bool ok = WIFEXITED(status) && WEXITSTATUS(status) == 0;
      if (!ok) {
        std::fprintf(stderr, "launch: process '%s' %s %d\n", name.c_str(),
                     WIFSIGNALED(status) ? "killed by signal" : "exited with",
                     WIFSIGNALED(status) ? WTERMSIG(status) : WEXITSTATUS(status));
        if (!terminating || exit_code == 0 || exit_code == kExitVerdict) exit_code = kExitError;
        if (!terminating) {
          terminating = true;
          terminate_all(SIGTERM);
          kill_deadline = std::chrono::steady_clock::now() + std::chrono::seconds(5);
        }
      }
      continue;
    }
    if (g_interrupted && !terminating) {
      terminating = true;
      terminate_all(SIGTERM);
      kill_deadline = std::chrono::steady_clock::now() + std::chrono::seconds(5);
    }
    if (std::chrono::steady_clock::now() > kill_deadline) terminate_all(SIGKILL);
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return g_interrupted ? kExitInterrupted : exit_code;
}

template <class T>
bool wait_matched(fdds::DataWriter* writer, double seconds) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
  while (std::chrono::steady_clock::now() < deadline) {
    fdds::PublicationMatchedStatus status;
    writer->get_publication_matched_status(status);
    if (status.current_count > 0) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return false;
}

/// Waits until the number of executors matched to `writer` has not changed for 1 s (at most
/// 5 s): a request written before an executor matched would never reach it.
int settle_matches(fdds::DataWriter* writer) {
  int last = -1;
  auto stable_since = std::chrono::steady_clock::now();
  const auto give_up = stable_since + std::chrono::seconds(5);
  for (;;) {
    fdds::PublicationMatchedStatus matched;
    writer->get_publication_matched_status(matched);
    const auto now = std::chrono::steady_clock::now();
    if (matched.current_count != last) {
      last = matched.current_count;
      stable_since = now;
    }
    if (now - stable_since >= std::chrono::seconds(1) || now > give_up) return last;
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
}

int command_swap(const Args& args) {
  if (args.positional.size() != 2) throw std::invalid_argument("swap needs COMPONENT PLUGIN");
  auto node = tool_node(args, "swap");
  QosSettings service;
  service.kind = QosKind::service;
  auto* reader = node->create_plain_reader(kReplyTopic,
                                           MessageTraits<msg::ExecutorReply>::type_name,
                                           service, nullptr);
  auto* writer = node->create_plain_writer(kRequestTopic,
                                           MessageTraits<msg::ExecutorRequest>::type_name,
                                           service);
  const double wait = args.number("wait", 10.0);
  if (!wait_matched<msg::ExecutorRequest>(writer, wait)) {
    std::fprintf(stderr, "swap: no executor found on the domain within %.1f s\n", wait);
    return 2;
  }
  const int executors = settle_matches(writer);
  int not_hosting = 0;
  msg::ExecutorRequest request;
  std::random_device random;
  request.request_id((static_cast<std::uint64_t>(random()) << 32) | random());
  request.client("foothold-swap-" + std::to_string(getpid()));
  request.kind(msg::REQUEST_SWAP);
  request.component_name(args.positional[0]);
  request.plugin(args.positional[1]);
  request.at_tick(static_cast<std::uint64_t>(args.number("at-tick", 0)));
  writer->write(&request);
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(wait);
  while (std::chrono::steady_clock::now() < deadline) {
    msg::ExecutorReply reply;
    fdds::SampleInfo info;
    while (reader->take_next_sample(&reply, &info) == ReturnCode_t::RETCODE_OK) {
      if (!info.valid_data || reply.request_id() != request.request_id()) continue;
      if (!reply.hosted()) {
        if (++not_hosting >= executors) {   // every executor said it does not host it
          std::fprintf(stderr, "swap: none of the %d executors on the domain runs component '%s'\n",
                       executors, args.positional[0].c_str());
          return 2;
        }
        continue;
      }
      std::printf("%s: %s (process %s, tick %llu)\n", reply.accepted() ? "swapped" : "refused",
                  reply.message().c_str(), reply.process().c_str(),
                  static_cast<unsigned long long>(reply.applied_tick()));
      return reply.accepted() ? 0 : 1;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  std::fprintf(stderr, "swap: no reply within %.1f s (is component '%s' running?)\n", wait,
               args.positional[0].c_str());
  return 2;
}

int command_stop(const Args& args) {
  auto node = tool_node(args, "stop");
  QosSettings service;
  service.kind = QosKind::service;
  auto* writer = node->create_plain_writer(kRequestTopic,
                                           MessageTraits<msg::ExecutorRequest>::type_name,
                                           service);
  if (!wait_matched<msg::ExecutorRequest>(writer, args.number("wait", 5.0))) {
    std::fprintf(stderr, "stop: no executor found on the domain\n");
    return 2;
  }
  settle_matches(writer);
  msg::ExecutorRequest request;
  request.kind(msg::REQUEST_STOP);
  request.client("foothold-stop");
  writer->write(&request);
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  std::puts("stop requested");
  return 0;
}

/// Collects what DDS discovery tells about topics.
class DiscoveryListener final : public fdds::DomainParticipantListener {
 public:
  struct TopicInfo {
    std::string type;
    std::set<std::string> writers, readers;
  };
  void on_participant_discovery(fdds::DomainParticipant*,
                                eprosima::fastrtps::rtps::ParticipantDiscoveryInfo&& info) override {
    std::lock_guard<std::mutex> lock(mutex);
    std::ostringstream prefix;
    prefix << info.info.m_guid.guidPrefix;
    names[prefix.str()] = info.info.m_participantName.to_string();
  }
  void on_publisher_discovery(fdds::DomainParticipant*,
                              eprosima::fastrtps::rtps::WriterDiscoveryInfo&& info) override {
    if (info.status != eprosima::fastrtps::rtps::WriterDiscoveryInfo::DISCOVERED_WRITER) return;
    std::lock_guard<std::mutex> lock(mutex);
    std::ostringstream prefix;
    prefix << info.info.guid().guidPrefix;
    auto& topic = topics[info.info.topicName().to_string()];
    topic.type = info.info.typeName().to_string();
    topic.writers.insert(prefix.str());
  }
  void on_subscriber_discovery(fdds::DomainParticipant*,
                               eprosima::fastrtps::rtps::ReaderDiscoveryInfo&& info) override {
    if (info.status != eprosima::fastrtps::rtps::ReaderDiscoveryInfo::DISCOVERED_READER) return;
    std::lock_guard<std::mutex> lock(mutex);
    std::ostringstream prefix;
    prefix << info.info.guid().guidPrefix;
    auto& topic = topics[info.info.topicName().to_string()];
    topic.type = info.info.typeName().to_string();
    topic.readers.insert(prefix.str());
  }
  std::string name_of(const std::string& prefix) {
    auto found = names.find(prefix);
    return found == names.end() ? prefix : found->second;
  }
  std::mutex mutex;
  std::map<std::string, TopicInfo> topics;
  std::map<std::string, std::string> names;
};

int command_topics(const Args& args) {
  auto node = tool_node(args, "topics");
  DiscoveryListener listener;
  node->participant().set_listener(&listener, fdds::StatusMask::none());
  std::this_thread::sleep_for(std::chrono::duration<double>(args.number("wait", 2.0)));
  node->participant().set_listener(nullptr);
  std::lock_guard<std::mutex> lock(listener.mutex);
  std::printf("%-28s %-34s %s\n", "TOPIC", "TYPE", "WRITERS / READERS");
  for (const auto& [name, topic] : listener.topics) {
    std::string writers, readers;
    for (const auto& w : topic.writers) writers += (writers.empty() ? "" : ", ") + listener.name_of(w);
    for (const auto& r : topic.readers) readers += (readers.empty() ? "" : ", ") + listener.name_of(r);
    std::printf("%-28s %-34s %zu w [%s] / %zu r [%s]\n", name.c_str(), topic.type.c_str(),
                topic.writers.size(), writers.c_str(), topic.readers.size(), readers.c_str());
  }
  return 0;
}

int command_echo(const Args& args) {
  if (args.positional.size() != 1) throw std::invalid_argument("echo needs a TOPIC");
  const std::string topic = args.positional[0];
  auto node = tool_node(args, "echo");
  // Learn the topic's type from discovery, then read it as a dynamic type built from the
  // TypeObject fastddsgen generated: one printer for every foothold type.
  DiscoveryListener listener;
  node->participant().set_listener(&listener, fdds::StatusMask::none());
  const double wait = args.number("wait", 5.0);
  std::string type_name;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(wait);
  while (type_name.empty() && std::chrono::steady_clock::now() < deadline) {
    {
      std::lock_guard<std::mutex> lock(listener.mutex);
      auto found = listener.topics.find(topic);
      if (found != listener.topics.end() && !found->second.writers.empty())
        type_name = found->second.type;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  node->participant().set_listener(nullptr);
  if (type_name.empty()) {
    std::fprintf(stderr, "echo: no writer of topic '%s' found within %.1f s\n", topic.c_str(), wait);
    return 2;
  }
  const MessageType* type = find_message_type(type_name);
  if (!type) {
    std::fprintf(stderr, "echo: topic '%s' has type %s, which is not a foothold type\n",
                 topic.c_str(), type_name.c_str());
    return 2;
  }
  SamplePrinter printer(type_name);
  std::unique_ptr<fdds::TopicDataType> support(type->make_type_support());
  QosSettings qos;
  auto* reader = node->create_plain_reader(topic, type_name, qos, nullptr);
  const long count = static_cast<long>(args.number("count", 0));
  long printed = 0;
  void* sample = support->createData();
  while (!g_interrupted && (count == 0 || printed < count)) {
    fdds::SampleInfo info;
    if (reader->take_next_sample(sample, &info) == ReturnCode_t::RETCODE_OK) {
      if (!info.valid_data) continue;
      std::printf("--- # %s (%s)\n%s", topic.c_str(), type_name.c_str(),
                  printer.print(sample).c_str());
      std::fflush(stdout);
      ++printed;
    } else {
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
  }
  support->deleteData(sample);
  return 0;
}

int command_walk(const Args& args) {
  if (!args.positional.empty()) throw std::invalid_argument("walk takes options only");
  auto node = tool_node(args, "walk");
  const std::string topic = args.option("topic", "walking_command");
  QosSettings qos;
  qos.foreign_writer = true;   // read by the pattern generator as an asynchronous input
  auto* writer = node->create_plain_writer(topic, MessageTraits<msg::WalkingCommand>::type_name, qos);
  const double wait = args.number("wait", 10.0);
  if (!wait_matched<msg::WalkingCommand>(writer, wait)) {
    std::fprintf(stderr, "walk: no reader of topic '%s' within %.1f s (is a pattern generator "
                 "running?)\n", topic.c_str(), wait);
    return 2;
  }
  settle_matches(writer);
  msg::WalkingCommand command;
  const bool stop = args.flags.count("stop") > 0;
  command.forward_velocity(stop ? 0.0 : args.number("forward", 0.0));
  command.lateral_velocity(stop ? 0.0 : args.number("lateral", 0.0));
  command.yaw_rate(stop ? 0.0 : args.number("yaw-rate", 0.0));
  command.walk(!stop);
  writer->write(&command);
  // Reliable delivery needs the writer alive until the reader acknowledged the sample.
  writer->wait_for_acknowledgments(eprosima::fastrtps::Duration_t(2, 0));
  std::printf("walking command sent on '%s': forward %.3f m/s, lateral %.3f m/s, yaw rate %.3f rad/s%s\n",
              topic.c_str(), command.forward_velocity(), command.lateral_velocity(),
              command.yaw_rate(), stop ? " (stop)" : "");
  return 0;
}

const char* state_name(msg::LifecycleState state) {
  switch (state) {
    case msg::STATE_UNCONFIGURED: return "unconfigured";
    case msg::STATE_INACTIVE: return "inactive";
    case msg::STATE_ACTIVE: return "active";
    case msg::STATE_ERROR: return "error";
    case msg::STATE_FINALIZED: return "finalized";
  }
  return "?";
}

int command_components(const Args& args) {
  auto node = tool_node(args, "components");
  QosSettings qos;
  qos.kind = QosKind::status;
  auto* reader = node->create_plain_reader(kStatusTopic,
                                           MessageTraits<msg::ComponentStatus>::type_name, qos,
                                           nullptr);
  std::map<std::string, msg::ComponentStatus> latest;
  const auto deadline = std::chrono::steady_clock::now() +
                        std::chrono::duration<double>(args.number("wait", 2.0));
  while (std::chrono::steady_clock::now() < deadline) {
    msg::ComponentStatus status;
    fdds::SampleInfo info;
    while (reader->take_next_sample(&status, &info) == ReturnCode_t::RETCODE_OK)
      if (info.valid_data)
        latest[status.process().to_string() + "/" + status.component_name().to_string()] = status;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  if (latest.empty()) {
    std::fprintf(stderr, "components: no executor status received\n");
    return 2;
  }
  std::printf("%-12s %-14s %-24s %-8s %9s %9s %9s %9s %8s %6s %8s %10s %6s  %s\n", "PROCESS",
              "COMPONENT", "PLUGIN", "STATE", "PERIOD", "P50", "P99", "MAX", "OVERRUNS", "ERRORS",
              "REJECTED", "SUPERSEDED", "LOST", "MESSAGE");
  for (const auto& [key, s] : latest) {
    std::printf("%-12s %-14s %-24s %-8s %7.1fms %7.1fus %7.1fus %7.1fus %8llu %6llu %8llu %10llu %6llu  %s\n",
                s.process().c_str(), s.component_name().c_str(), s.plugin().c_str(),
                state_name(s.state()), s.period() * 1e3, s.update_p50() * 1e6,
                s.update_p99() * 1e6, s.update_max() * 1e6,
                static_cast<unsigned long long>(s.overruns()),
                static_cast<unsigned long long>(s.errors()),
                static_cast<unsigned long long>(s.rejected_samples()),
                static_cast<unsigned long long>(s.superseded_samples()),
                static_cast<unsigned long long>(s.lost_samples()), s.message().c_str());
    // The age of what the component used from other processes, per input, below its line.
    for (const auto& age : s.input_ages())
      std::printf("%-12s   <- %-24s age p50 %7.1fus p99 %7.1fus max %9.1fus (%.1f, %.1f, %.1f "
                  "periods; %llu updates)\n",
                  "", age.topic().c_str(), age.p50() * 1e6, age.p99() * 1e6, age.max() * 1e6,
                  age.p50() / s.period(), age.p99() / s.period(), age.max() / s.period(),
                  static_cast<unsigned long long>(age.samples()));
  }
  return 0;
}

#ifdef FOOTHOLD_WITH_HQP
int command_hqp(const Args& args) {
  if (args.positional.size() != 2 || args.positional[0] != "solve")
    throw std::invalid_argument("usage: foothold hqp solve [--solver cascade|hcod] FILE.json");
  const std::string file = args.positional[1];
  std::ifstream in(file);
  if (!in) throw std::runtime_error(file + ": cannot read");
  std::stringstream text;
  text << in.rdbuf();
  std::string solver_name;
  const hqp::HqpProblem problem = hqp::problem_from_json(text.str(), file, &solver_name);
  solver_name = args.option("solver", solver_name.empty() ? "cascade" : solver_name);
  std::unique_ptr<hqp::HqpSolver> solver;
  if (solver_name == "cascade") solver = std::make_unique<hqp::CascadeHqpSolver>();
  else if (solver_name == "hcod") solver = std::make_unique<hqp::HcodSolver>();
  else throw std::invalid_argument("unknown solver '" + solver_name + "'; available: cascade, hcod");
  hqp::HqpSolution solution;
  solver->solve(problem, solution);
  std::fputs(hqp::solution_to_json(problem, solution).c_str(), stdout);
  return solution.status == hqp::HqpStatus::optimal ? 0 : 1;
}
#endif

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2 || std::string(argv[1]) == "help" || std::string(argv[1]) == "--help") {
    usage();
    return argc < 2 ? 2 : 0;
  }
  struct sigaction action {};
  action.sa_handler = on_signal;
  sigaction(SIGINT, &action, nullptr);
  sigaction(SIGTERM, &action, nullptr);
  const std::string command = argv[1];
  for (int i = 2; i < argc; ++i) {
    const std::string word = argv[i];
    if (word == "--help" || word == "-h") {
      if (command_usage(command)) return kExitCompleted;
      break;
    }
  }
  try {
    if (command == "run")
      return command_run(parse_args(argc, argv, 2, {"process", "record", "ticks", "set", "domain", "isolate", "mode", "transport", "lockstep-link"}, {"quiet", "record-all", "no-progress"}),
                         false);
    if (command == "check") return command_run(parse_args(argc, argv, 2, {"set", "isolate", "mode", "transport", "lockstep-link"}, {"quiet"}), true);
    if (command == "launch")
      return command_launch(parse_args(argc, argv, 2, {"record-dir", "set", "isolate", "mode", "transport", "lockstep-link"}, {"quiet"}), argv[0]);
    if (command == "swap")
      return command_swap(parse_args(argc, argv, 2, with_common({"at-tick", "wait"}), {}));
    if (command == "stop") return command_stop(parse_args(argc, argv, 2, with_common({"wait"}), {}));
    if (command == "topics")
      return command_topics(parse_args(argc, argv, 2, with_common({"wait"}), {}));
    if (command == "echo")
      return command_echo(parse_args(argc, argv, 2, with_common({"count", "wait"}), {}));
    if (command == "components")
      return command_components(parse_args(argc, argv, 2, with_common({"wait"}), {}));
    if (command == "record")
      return tools::command_record(std::vector<std::string>(argv + 2, argv + argc));
    if (command == "view") {
      std::vector<std::string> words(argv + 2, argv + argc);
      for (auto& w : words)
        if (w == "-o") w = "--output";
      std::vector<char*> rebuilt = {argv[0], argv[1]};
      for (auto& w : words) rebuilt.push_back(w.data());
      const Args args = parse_args(static_cast<int>(rebuilt.size()), rebuilt.data(), 2, {"output", "every"}, {});
      return tools::command_view(args.positional, args.option("output", ""),
                                 static_cast<int>(args.number("every", 1)));
    }
    if (command == "walk")
      return command_walk(parse_args(argc, argv, 2,
                                     with_common({"forward", "lateral", "yaw-rate", "topic", "wait"}),
                                     {"stop"}));
    if (command == "security") return command_security(parse_args(argc, argv, 2, {}, {}));
    if (command == "campaign") return tools::command_campaign(std::vector<std::string>(argv + 2, argv + argc));
    if (command == "describe") return tools::command_describe(std::vector<std::string>(argv + 2, argv + argc));
#ifdef FOOTHOLD_WITH_HQP
    if (command == "hqp") return command_hqp(parse_args(argc, argv, 2, {"solver"}, {}));
#endif
    std::fprintf(stderr, "foothold: unknown command '%s'\n", command.c_str());
    usage();
    return 2;
  } catch (const std::invalid_argument& error) {   // the command line (options, arguments)
    std::fprintf(stderr, "foothold %s: %s (see foothold %s --help)\n", command.c_str(), error.what(),
                 command.c_str());
    return kExitUsage;
  } catch (const std::exception& error) {
    std::fprintf(stderr, "foothold %s: %s\n", command.c_str(), error.what());
    return kExitError;
  }
}
