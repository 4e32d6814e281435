// Framework figures (issue "framework core"): in-process topic hop, cross-process hop over
// shared memory, executor overhead per tick with 5 no-op components, and the period error
// of a 1 kHz realtime loop. Run in Release: `./setup.sh bench`.
#include <benchmark/benchmark.h>

#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <thread>

#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>

#include "foothold/runtime/executor.hpp"

using namespace foothold;
using namespace foothold::runtime;
namespace fdds = eprosima::fastdds::dds;

namespace {

/// Publishes a sample of type T every tick (sized like the real ones).
template <class T>
class Writer final : public Component {
 public:
  void declare(Declarations& d) override { d.output(out_, "hop"); }
  void activate() override {
    out_.preallocate([](T& sample) { size(sample); });
  }
  UpdateStatus update(const Tick& tick) noexcept override {
    T& sample = out_.sample();
    touch(sample, tick.time);
    out_.publish();
    return UpdateStatus::ok;
  }
  static void size(msg::RobotState& s) {
    s.joint_position().assign(30, 0.1);
    s.joint_velocity().assign(30, 0.2);
    s.joint_effort().assign(30, 0.3);
  }
  static void touch(msg::RobotState& s, double t) { s.joint_position()[0] = t; }
  static void size(msg::HqpProblem& p) {
    // A walking-sized problem: 60 variables, 5 levels, 150 rows, torque + acceleration maps.
    p.num_variables(60);
    p.a().assign(150 * 60, 0.5);
    p.lower().assign(150, -1.0);
    p.upper().assign(150, 1.0);
    p.equality().assign(150, false);
    p.levels().resize(5);
    p.output_size(36);
    p.y0().assign(36, 0.0);
    p.y_matrix().assign(36 * 60, 0.25);
  }
  static void touch(msg::HqpProblem& p, double t) { p.a()[0] = t; }

 private:
  OutputPort<T> out_;
};

template <class T>
class Reader final : public Component {
 public:
  void declare(Declarations& d) override { d.input(in_, "hop"); }
  UpdateStatus update(const Tick&) noexcept override {
    const T* sample = in_.get();
    if (!sample || !in_.fresh()) return UpdateStatus::error;   // the hop must be seen
    benchmark::DoNotOptimize(sample);
    return UpdateStatus::ok;
  }

 private:
  InputPort<T> in_;
};

class NoOp final : public Component {
 public:
  void declare(Declarations&) override {}
  UpdateStatus update(const Tick&) noexcept override { return UpdateStatus::ok; }
};

Deployment deployment_of(const std::string& components, const char* mode = "lockstep",
                         int priority = 0) {
  return parse_deployment("<deployment name=\"bench\" period=\"0.001\" mode=\"" +
                              std::string(mode) + "\">\n<process name=\"p\" priority=\"" +
                              std::to_string(priority) + "\">\n" + components +
                              "</process>\n</deployment>\n",
                          "bench.xml", "/tmp");
}

constexpr std::uint64_t kTicksPerRun = 1000;

/// One benchmark iteration = one tick (manual time: each run() executes kTicksPerRun ticks).
void run_ticks(benchmark::State& state, Executor& executor) {
  for (auto _ : state) {
    const auto start = std::chrono::steady_clock::now();
    const RunResult result = executor.run();
    const std::chrono::duration<double> elapsed = std::chrono::steady_clock::now() - start;
    if (result.failed) state.SkipWithError(result.failure.c_str());
    state.SetIterationTime(elapsed.count() / static_cast<double>(kTicksPerRun));
  }
}

template <class T>
void BM_InProcessHop(benchmark::State& state) {
  ExecutorOptions options;
  options.use_dds = false;
  options.verbose = false;
  options.max_ticks = kTicksPerRun;
  options.builtin_plugins["writer"] = [] { return std::make_unique<Writer<T>>(); };
  options.builtin_plugins["reader"] = [] { return std::make_unique<Reader<T>>(); };
  Executor executor(deployment_of("<component name=\"w\" plugin=\"writer\"/>\n"
                                  "<component name=\"r\" plugin=\"reader\"/>\n"),
                    options);
  executor.setup();
  run_ticks(state, executor);
}
BENCHMARK_TEMPLATE(BM_InProcessHop, msg::RobotState)->Unit(benchmark::kMicrosecond)->UseManualTime()->Iterations(200)->Repetitions(5)->ReportAggregatesOnly(true);
BENCHMARK_TEMPLATE(BM_InProcessHop, msg::HqpProblem)->Unit(benchmark::kMicrosecond)->UseManualTime()->Iterations(200)->Repetitions(5)->ReportAggregatesOnly(true);

void BM_ExecutorOverhead5NoOp(benchmark::State& state) {
  ExecutorOptions options;
  options.use_dds = true;   // the real executor: participant, status thread, request reader
  options.verbose = false;
  options.max_ticks = kTicksPerRun;
  options.builtin_plugins["noop"] = [] { return std::make_unique<NoOp>(); };
  std::string components;
  for (int i = 0; i < 5; ++i)
    components += "<component name=\"c" + std::to_string(i) + "\" plugin=\"noop\"/>\n";
  Executor executor(deployment_of(components), options);
  executor.setup();
  run_ticks(state, executor);
}
BENCHMARK(BM_ExecutorOverhead5NoOp)->Unit(benchmark::kMicrosecond)->UseManualTime()->Iterations(200)->Repetitions(5)->ReportAggregatesOnly(true);

/// Cross-process hop over shared memory: a child process echoes every RobotState it receives
/// on "bench_ping" to "bench_pong"; one hop is half the round trip. Argument 0: both sides
/// block until a sample is there (wait_for_unread_message); 1: both poll take() in a loop
/// (what a reader that spins instead of sleeping gets).
void BM_CrossProcessShmHop(benchmark::State& state) {
  const bool poll = state.range(0) == 1;
  const int domain = 77;   // must match run_shm_echo()
  QosSettings qos;
  qos.kind = QosKind::control;
  qos.mode = RunMode::realtime;
  // A fresh process (fork + exec): Fast DDS must not be used in a forked copy of a process
  // whose participants' threads did not survive the fork.
  const pid_t child = fork();
  if (child == 0) {
    execl("/proc/self/exe", "framework_bench", "--shm-echo", poll ? "poll" : "wait",
          static_cast<char*>(nullptr));
    _exit(127);
  }
  DdsNode node(domain, Transport::shm, "bench-ping");
  auto* out = node.create_plain_writer("bench_ping", "foothold::msg::RobotState", qos);
  auto* in = node.create_plain_reader("bench_pong", "foothold::msg::RobotState", qos, nullptr);
  for (int i = 0; i < 500; ++i) {   // wait for both directions to match
    fdds::PublicationMatchedStatus w;
    fdds::SubscriptionMatchedStatus r;
    out->get_publication_matched_status(w);
    in->get_subscription_matched_status(r);
    if (w.current_count > 0 && r.current_count > 0) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  // Matching is seen from this side; give the echo side time to match its writer too.
  std::this_thread::sleep_for(std::chrono::milliseconds(500));
  msg::RobotState ping, pong;
  Writer<msg::RobotState>::size(ping);
  fdds::SampleInfo info;
  std::uint64_t tick = 0;
  for (auto _ : state) {
    const auto start = std::chrono::steady_clock::now();
    ping.tick(++tick);
    out->write(&ping);
    bool back = false;
    while (!back) {
      if (poll) {
        if (std::chrono::steady_clock::now() - start > std::chrono::seconds(1)) {
          state.SkipWithError("no echo within 1 s");
          break;
        }
      } else if (!in->wait_for_unread_message(eprosima::fastrtps::Duration_t(1, 0))) {
        state.SkipWithError("no echo within 1 s");
        break;
      }
      back = in->take_next_sample(&pong, &info) == ReturnCode_t::RETCODE_OK && info.valid_data &&
             pong.tick() == tick;
    }
    if (!back) break;
    // Report the one-way hop: half the round trip.
    const std::chrono::duration<double> elapsed = std::chrono::steady_clock::now() - start;
    state.SetIterationTime(elapsed.count() / 2.0);
  }
  ping.tick(~0ull);
  out->write(&ping);
  waitpid(child, nullptr, 0);
}
BENCHMARK(BM_CrossProcessShmHop)->Arg(0)->Arg(1)->Unit(benchmark::kMicrosecond)->UseManualTime()->Iterations(3000)->Repetitions(3);

/// 1 kHz realtime loop with 5 no-op components for FOOTHOLD_RT_SECONDS (default 60) s. The
/// period error is |tick start - its absolute deadline|; this VM shows millisecond maxima,
/// so p99 is the figure to judge.
void BM_Realtime1kHzPeriodError(benchmark::State& state) {
  const char* env = std::getenv("FOOTHOLD_RT_SECONDS");
  const double seconds = env ? std::atof(env) : 60.0;
  for (auto _ : state) {
    ExecutorOptions options;
    options.use_dds = false;
    options.verbose = false;
    options.max_ticks = static_cast<std::uint64_t>(seconds * 1000);
    options.builtin_plugins["noop"] = [] { return std::make_unique<NoOp>(); };
    std::string components;
    for (int i = 0; i < 5; ++i)
      components += "<component name=\"c" + std::to_string(i) + "\" plugin=\"noop\"/>\n";
    // SCHED_FIFO 80 + mlockall when permitted (a notice says when not).
    options.verbose = true;
    Executor executor(deployment_of(components, "realtime", 80), options);
    executor.setup();
    const RunResult result = executor.run();
    state.counters["p50_us"] = result.period_error.quantile(0.5) * 1e6;
    state.counters["p99_us"] = result.period_error.quantile(0.99) * 1e6;
    state.counters["max_us"] = result.period_error.max() * 1e6;
    state.counters["overruns"] = static_cast<double>(result.overruns);
    state.counters["ticks"] = static_cast<double>(result.ticks);
  }
}
BENCHMARK(BM_Realtime1kHzPeriodError)->Unit(benchmark::kSecond)->Iterations(1);

/// The echo side of BM_CrossProcessShmHop, in its own process.
int run_shm_echo(bool poll) {
  QosSettings qos;
  qos.kind = QosKind::control;
  qos.mode = RunMode::realtime;
  DdsNode node(77, Transport::shm, "bench-echo");
  auto* in = node.create_plain_reader("bench_ping", "foothold::msg::RobotState", qos, nullptr);
  auto* out = node.create_plain_writer("bench_pong", "foothold::msg::RobotState", qos);
  msg::RobotState sample;
  fdds::SampleInfo info;
  const auto end = std::chrono::steady_clock::now() + std::chrono::seconds(120);
  while (std::chrono::steady_clock::now() < end) {
    if ((poll || in->wait_for_unread_message(eprosima::fastrtps::Duration_t(0, 100000000))) &&
        in->take_next_sample(&sample, &info) == ReturnCode_t::RETCODE_OK && info.valid_data) {
      if (sample.tick() == ~0ull) break;
      out->write(&sample);
    }
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc == 3 && std::string(argv[1]) == "--shm-echo")
    return run_shm_echo(std::string(argv[2]) == "poll");
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
