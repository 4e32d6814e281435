// Framework figures: in-process topic hop, cross-process hop over Fast DDS's shared memory
// and over the lockstep ring, executor overhead per tick with 5 no-op components, and the period error
// of a 1 kHz realtime loop. Run in Release: `./setup.sh bench`.
#include <benchmark/benchmark.h>

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <thread>

#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>

#include "foothold/ports.hpp"
#include "foothold/runtime/executor.hpp"
#include "foothold/runtime/lockstep_ring.hpp"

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
    s.base_pose().orientation()[0] = 1.0;   // a unit quaternion: the sample passes the checks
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

/// The lockstep link's hop (lockstep_ring.hpp), as the executor makes it: the writer
/// serializes the newest RobotState of a channel into its ring, the reader waits on its ring
/// and decodes the sample into its channel. A child process echoes "ping" back on "pong";
/// one hop is half the round trip. Argument: how long a reader spins before it sleeps on the
/// futex, in us (0: it sleeps at once; 500: the deployments' default).
void BM_CrossProcessLockstepRingHop(benchmark::State& state) {
  const auto spin = std::chrono::microseconds(state.range(0));
  const std::string prefix = "/foothold-bench-" + std::to_string(getpid());
  const MessageType& type = *find_message_type("foothold::msg::RobotState");
  auto ping = type.make_channel("ping");
  auto pong = type.make_channel("pong");
  auto out = LockstepRing::create(prefix + "-ping", ping->max_serialized_size());
  const pid_t child = fork();
  if (child == 0) {
    execl("/proc/self/exe", "framework_bench", "--ring-echo", prefix.c_str(),
          std::to_string(state.range(0)).c_str(), static_cast<char*>(nullptr));
    _exit(127);
  }
  std::unique_ptr<LockstepRing> in;
  std::string why;
  for (int i = 0; i < 500 && !(in && out->attached_readers() == 1); ++i) {
    if (!in) in = LockstepRing::attach(prefix + "-pong", &why);
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  if (!in || out->attached_readers() != 1) {
    state.SkipWithError(("no echo process: " + why).c_str());
    kill(child, SIGKILL);
    waitpid(child, nullptr, 0);
    return;
  }
  auto& slots = *static_cast<TopicSlots<msg::RobotState>*>(ping->slots());
  for (auto& sample : slots.sample) Writer<msg::RobotState>::size(sample);
  std::uint64_t tick = 0;
  auto send = [&](std::uint64_t stamp) {
    msg::RobotState& sample = slots.writable();
    sample.tick(stamp);
    slots.commit(stamp);
    std::size_t capacity = 0;
    std::uint8_t* slot = nullptr;
    while (!(slot = out->next_slot(&capacity))) out->wait_for_space(std::chrono::seconds(1));
    out->publish(ping->serialize_newest_into(slot, capacity));
  };
  for (auto _ : state) {
    const auto start = std::chrono::steady_clock::now();
    send(++tick);
    std::uint64_t back = 0;
    while (!pong->newest_tick(&back) || back != tick) {
      if (!in->wait_for_sample(spin, std::chrono::seconds(1))) break;
      pong->receive(*in, ~0ull);
    }
    if (back != tick) {
      state.SkipWithError("no echo within 1 s");
      break;
    }
    const std::chrono::duration<double> elapsed = std::chrono::steady_clock::now() - start;
    state.SetIterationTime(elapsed.count() / 2.0);
  }
  send(~0ull);
  waitpid(child, nullptr, 0);
}
BENCHMARK(BM_CrossProcessLockstepRingHop)->Arg(0)->Arg(500)->Unit(benchmark::kMicrosecond)->UseManualTime()->Iterations(3000)->Repetitions(3);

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

/// The echo side of BM_CrossProcessLockstepRingHop: what arrives on PREFIX-ping goes back
/// on PREFIX-pong, through the channels as the executor does it.
int run_ring_echo(const std::string& prefix, int spin_us) {
  const auto spin = std::chrono::microseconds(spin_us);
  const MessageType& type = *find_message_type("foothold::msg::RobotState");
  auto channel = type.make_channel("ping");
  std::string why;
  std::unique_ptr<LockstepRing> in;
  for (int i = 0; i < 500 && !in; ++i) {
    in = LockstepRing::attach(prefix + "-ping", &why);
    if (!in) std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  if (!in) return 1;
  auto out = LockstepRing::create(prefix + "-pong", channel->max_serialized_size());
  std::uint64_t tick = 0;
  for (;;) {
    if (!in->wait_for_sample(spin, std::chrono::seconds(5))) return 1;
    channel->receive(*in, ~0ull);
    if (!channel->newest_tick(&tick) || tick == ~0ull) return 0;
    std::size_t capacity = 0;
    std::uint8_t* slot = nullptr;
    while (!(slot = out->next_slot(&capacity))) out->wait_for_space(std::chrono::seconds(1));
    out->publish(channel->serialize_newest_into(slot, capacity));
  }
}

}  // namespace

int main(int argc, char** argv) {
  if (argc == 3 && std::string(argv[1]) == "--shm-echo")
    return run_shm_echo(std::string(argv[2]) == "poll");
  if (argc == 4 && std::string(argv[1]) == "--ring-echo")
    return run_ring_echo(argv[2], std::atoi(argv[3]));
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
