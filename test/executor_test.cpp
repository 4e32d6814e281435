// The executor with real plugins: lockstep determinism, data-flow order, runtime swap,
// period/overrun accounting on an injected clock, and no allocation in update().
#include <gtest/gtest.h>

#include <array>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <cstdlib>
#include <fstream>
#include <new>
#include <sstream>
#include <thread>

#include "foothold/runtime/executor.hpp"
#include "foothold/runtime/mcap.hpp"
#include "foothold/runtime/recording.hpp"

using namespace foothold;
using namespace foothold::runtime;

#include "support/allocation_counter.hpp"

using foothold::test::count_allocations;

namespace {

std::string source(const std::string& relative) {
  return std::string(FOOTHOLD_SOURCE_DIR) + "/" + relative;
}

std::string read_file(const std::string& path) {
  std::ifstream in(path);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

struct Sample {
  std::string topic;
  std::uint64_t tick;
  std::string hex;
};

/// The samples of an MCAP recording, in file order, with their CDR bytes as hex.
std::vector<Sample> read_record(const std::string& path) {
  std::vector<Sample> samples;
  const foothold::runtime::mcap::Reader reader(path);
  EXPECT_FALSE(reader.recovered()) << path << ": " << reader.recovery_note();
  double period = 0.0;
  if (const auto* m = reader.find_metadata(foothold::runtime::kDeploymentMetadata))
    period = std::stod(m->entries.at("period"));
  reader.for_each_message([&](const foothold::runtime::mcap::MessageView& m) {
    static const char* digits = "0123456789abcdef";
    Sample s;
    s.topic = reader.channels().at(m.channel_id).topic;
    s.tick = static_cast<std::uint64_t>(static_cast<double>(m.log_time) * 1e-9 / period + 0.5);
    for (std::size_t i = 0; i < m.size; ++i) {
      s.hex += digits[m.data[i] >> 4];
      s.hex += digits[m.data[i] & 15];
    }
    samples.push_back(std::move(s));
  });
  return samples;
}

/// First effort of a recorded JointCommand (CDR little endian, after the encapsulation).
double first_effort(const std::string& hex) {
  std::vector<std::uint8_t> bytes(hex.size() / 2);
  for (std::size_t i = 0; i < bytes.size(); ++i)
    bytes[i] = static_cast<std::uint8_t>(std::stoi(hex.substr(2 * i, 2), nullptr, 16));
  const std::uint8_t* body = bytes.data() + 4;
  // tick (8) sim_time (8) mode (4) effort length (4) effort[0] (8, aligned to 8 -> offset 24)
  double value;
  std::memcpy(&value, body + 24, sizeof value);
  return value;
}

ExecutorOptions quiet_local() {
  ExecutorOptions options;
  options.use_dds = false;
  options.verbose = false;
  return options;
}

}  // namespace

TEST(Executor, DataFlowOrderPutsWritersBeforeTheirDirectReaders) {
  Executor executor(load_deployment(source("test/deployments/pipeline3.xml")), quiet_local());
  executor.setup();
  // plant reads joint_command with delay 1, so the chain starts at the plant.
  EXPECT_EQ(executor.execution_order(), (std::vector<std::string>{"plant", "controller", "limiter"}));
}

TEST(Executor, LockstepRunsAreBitIdentical) {
  std::string records[2];
  for (int run = 0; run < 2; ++run) {
    ExecutorOptions options = quiet_local();
    options.record_path = ::testing::TempDir() + "/determinism" + std::to_string(run) + ".mcap";
    options.max_ticks = 1500;
    Executor executor(load_deployment(source("test/deployments/pipeline3.xml")), options);
    executor.setup();
    const RunResult result = executor.run();
    EXPECT_FALSE(result.failed) << result.failure;
    EXPECT_EQ(result.ticks, 1500u);
    records[run] = read_file(options.record_path);
  }
  const auto samples = read_record(::testing::TempDir() + "/determinism0.mcap");
  EXPECT_EQ(samples.size(), 3u * 1500u - 0u);   // 3 topics, every tick
  EXPECT_EQ(records[0], records[1]);
}

TEST(Executor, AnUnwritableRecordingFailsBeforeTheFirstTickNamingThePath) {
  ExecutorOptions options = quiet_local();
  options.record_path = "/nonexistent/x.mcap";
  Executor executor(load_deployment(source("test/deployments/pipeline3.xml")), options);
  try {
    executor.setup();
    FAIL() << "setup() accepted an unwritable recording path";
  } catch (const std::exception& error) {
    EXPECT_NE(std::string(error.what()).find("'/nonexistent/x.mcap'"), std::string::npos) << error.what();
  }
  EXPECT_EQ(executor.current_tick(), 0u);
}

TEST(Executor, RecordPolicyThinsDenseTopicsAndKeepsSparseOnes) {
  std::string xml = read_file(source("test/deployments/pipeline3.xml"));
  const std::string first_process = "  <process name=\"sim\">";
  ASSERT_NE(xml.find(first_process), std::string::npos);
  xml.insert(xml.find(first_process),
             "  <record every=\"10\"><topic name=\"joint_command_raw\" every=\"0\"/></record>\n");
  ExecutorOptions options = quiet_local();
  options.record_path = ::testing::TempDir() + "/policy.mcap";
  options.max_ticks = 1000;
  Executor executor(parse_deployment(xml, "pipeline3.xml", source("test/deployments")), options);
  executor.setup();
  ASSERT_FALSE(executor.run().failed);
  std::map<std::string, std::vector<std::uint64_t>> ticks;
  for (const auto& sample : read_record(options.record_path)) ticks[sample.topic].push_back(sample.tick);
  EXPECT_EQ(ticks.count("joint_command_raw"), 0u);
  ASSERT_EQ(ticks["robot_state"].size(), 100u);
  for (std::size_t i = 0; i < 100; ++i) EXPECT_EQ(ticks["robot_state"][i], 10 * i);
}

TEST(Executor, SwapMidRunMissesNoTickAndChangesTheOutputFromThatTick) {
  ExecutorOptions options = quiet_local();
  options.record_path = ::testing::TempDir() + "/swap.mcap";
  options.max_ticks = 20000;
  Executor executor(load_deployment(source("deploy/pendulum_hold.xml")), options);
  executor.setup();
  msg::ExecutorReply reply;
  std::thread swapper([&] {
    while (executor.current_tick() < 200) std::this_thread::sleep_for(std::chrono::milliseconds(1));
    // Refused swaps leave the old instance running.
    const auto wrong_ports = executor.swap("controller", "effort_limiter");
    EXPECT_FALSE(wrong_ports.accepted());
    EXPECT_NE(wrong_ports.message().to_string().find("does not declare the same ports"), std::string::npos)
        << wrong_ports.message();
    const auto missing = executor.swap("controller", "no_such_plugin");
    EXPECT_FALSE(missing.accepted());
    EXPECT_NE(missing.message().to_string().find("libfoothold_no_such_plugin.so not found"), std::string::npos);
    reply = executor.swap("controller", std::string(FOOTHOLD_TEST_PLUGIN_DIR) +
                                            "/libfoothold_test_constant_effort.so");
  });
  const RunResult result = executor.run();
  swapper.join();
  ASSERT_FALSE(result.failed) << result.failure;
  ASSERT_TRUE(reply.accepted()) << reply.message();
  const std::uint64_t applied = reply.applied_tick();
  EXPECT_GT(applied, 200u);
  EXPECT_LT(applied, 20000u);
  // Parameters of the deployment the new plugin does not declare are reported as ignored.
  EXPECT_NE(reply.message().to_string().find("parameter 'kp' is not declared"), std::string::npos)
      << reply.message();

  std::uint64_t expected_tick = 0;
  int constant_before = 0, constant_after = 0, commands_after = 0;
  for (const auto& sample : read_record(options.record_path)) {
    if (sample.topic != "joint_command") continue;
    EXPECT_EQ(sample.tick, expected_tick) << "a tick was missed";
    expected_tick = sample.tick + 1;
    const bool constant = first_effort(sample.hex) == 0.25;
    if (sample.tick < applied) constant_before += constant;
    else {
      constant_after += constant;
      ++commands_after;
    }
  }
  EXPECT_EQ(expected_tick, 20000u);
  EXPECT_EQ(constant_before, 0);
  EXPECT_EQ(constant_after, commands_after);
  const auto reports = executor.reports();
  EXPECT_NE(reports[1].plugin.find("test_constant_effort"), std::string::npos);
}

namespace {
/// Spends a scripted amount of (manual) time in update().
class Busy final : public Component {
 public:
  Busy(ManualClock& clock, std::int64_t normal_ns, std::int64_t slow_ns, int slow_every)
      : clock_(clock), normal_ns_(normal_ns), slow_ns_(slow_ns), slow_every_(slow_every) {}
  void declare(Declarations&) override {}
  UpdateStatus update(const Tick& tick) noexcept override {
    clock_.advance(tick.index % static_cast<std::uint64_t>(slow_every_) == 5 ? slow_ns_ : normal_ns_);
    return UpdateStatus::ok;
  }

 private:
  ManualClock& clock_;
  std::int64_t normal_ns_, slow_ns_;
  int slow_every_;
};
}  // namespace

TEST(Executor, PeriodAndOverrunAccountingOnAnInjectedClock) {
  const std::string xml =
      "<deployment name=\"clocked\" period=\"0.001\" mode=\"realtime\" duration=\"1\">\n"
      "<process name=\"p\"><component name=\"busy\" plugin=\"busy\"/></process>\n</deployment>";
  auto clock = std::make_shared<ManualClock>();
  ExecutorOptions options = quiet_local();
  options.clock = clock;
  // 0.3 ms per tick, 2.5 ms every 100th tick: each slow tick overruns and skips 2 deadlines.
  options.builtin_plugins["busy"] = [clock] {
    return std::make_unique<Busy>(*clock, 300000, 2500000, 100);
  };
  Executor executor(parse_deployment(xml, "clocked.xml", "/tmp"), options);
  executor.setup();
  const RunResult result = executor.run();
  ASSERT_FALSE(result.failed) << result.failure;
  EXPECT_EQ(result.ticks, 1000u);
  EXPECT_EQ(result.overruns, 10u);
  EXPECT_EQ(result.missed_deadlines, 20u);
  // Ticks start exactly on their deadlines with this clock.
  EXPECT_EQ(result.period_error.max(), 0.0);
  // 1000 ticks of 1 ms plus 2 skipped deadlines per overrun.
  EXPECT_EQ(clock->now_ns(), (1000 + 20) * 1000000LL - 1000000LL + 300000LL);
  const auto reports = executor.reports();
  ASSERT_EQ(reports.size(), 1u);
  EXPECT_NEAR(reports[0].update_p50, 300e-6, 300e-6 * 0.06);
  EXPECT_NEAR(reports[0].update_max, 2.5e-3, 1e-12);
  EXPECT_EQ(reports[0].updates, 1000u);
}

TEST(Executor, ShippedComponentsDoNotAllocateInUpdate) {
  ExecutorOptions options = quiet_local();
  options.max_ticks = 3000;
  std::map<std::string, long> per_component;
  std::uint64_t updates = 0;
  options.update_observer = [&](const std::string& component, bool before) {
    if (before) {
      foothold::test::allocations = 0;
      // The first ticks may size buffers (first sample of each size): they are not counted.
      count_allocations = ++updates > 30;
    } else {
      count_allocations = false;
      per_component[component] += foothold::test::allocations.load();
    }
  };
  Executor executor(load_deployment(source("test/deployments/pipeline3.xml")), options);
  executor.setup();
  const RunResult result = executor.run();
  ASSERT_FALSE(result.failed) << result.failure;
  ASSERT_EQ(per_component.size(), 3u);
  EXPECT_EQ(per_component["controller"], 0) << "joint_pd allocated in update()";
  EXPECT_EQ(per_component["limiter"], 0) << "effort_limiter allocated in update()";
  // Known gap, measured and not hidden: Simbody's integrator allocates inside stepTo()
  // (about 150 allocations per tick here). The humanoid plant must fix or isolate this.
  std::printf("simbody_pendulum: %ld allocations in %llu updates (Simbody stepTo)\n",
              per_component["plant"], static_cast<unsigned long long>(result.ticks - 10));
  RecordProperty("plant_allocations", static_cast<int>(per_component["plant"]));
}

TEST(Executor, AComponentErrorStopsALockstepRunLoudly) {
  // joint_pd configured for 3 joints fed by a 2-link plant: update() reports an error.
  const std::string xml =
      "<deployment name=\"mismatch\" duration=\"1\" root=\"" + std::string(FOOTHOLD_SOURCE_DIR) + "\">\n"
      "<process name=\"p\">\n<component name=\"plant\" plugin=\"simbody_pendulum\"/>\n"
      "<component name=\"pd\" plugin=\"joint_pd\"><param name=\"joints\" value=\"3\"/></component>\n"
      "</process>\n</deployment>";
  Executor executor(parse_deployment(xml, "m.xml", "/tmp"), quiet_local());
  executor.setup();
  const RunResult result = executor.run();
  EXPECT_TRUE(result.failed);
  EXPECT_NE(result.failure.find("component 'pd' failed at tick 0: robot_state has 2 joints"),
            std::string::npos) << result.failure;
  EXPECT_EQ(executor.reports()[1].state, LifecycleState::error);
}

namespace {
/// A JointCommand source whose efforts are NaN on every 7th tick, 0.5 N m otherwise.
class SometimesNaN final : public Component {
 public:
  void declare(Declarations& d) override { d.output(out_, "joint_command"); }
  void activate() override {
    out_.preallocate([](msg::JointCommand& c) { c.effort().reserve(msg::MAX_JOINTS); });
  }
  UpdateStatus update(const Tick& tick) noexcept override {
    msg::JointCommand& c = out_.sample();
    c.mode(msg::COMMAND_EFFORT);
    c.effort().assign(2, tick.index % 7 == 3 ? std::nan("") : 0.5);
    out_.publish();
    return UpdateStatus::ok;
  }

 private:
  OutputPort<msg::JointCommand> out_;
};

/// Joint positions of every recorded RobotState (2 joints), by tick.
std::vector<std::array<double, 2>> recorded_positions(const std::string& path) {
  std::vector<std::array<double, 2>> positions;
  for (const auto& sample : read_record(path)) {
    if (sample.topic != "robot_state") continue;
    std::vector<std::uint8_t> bytes(sample.hex.size() / 2);
    for (std::size_t i = 0; i < bytes.size(); ++i)
      bytes[i] = static_cast<std::uint8_t>(std::stoi(sample.hex.substr(2 * i, 2), nullptr, 16));
    // After the encapsulation: tick, sim_time, pose (7), two Vector3 = 15 doubles, then the
    // joint_position length (4 bytes) padded to 8, then the values.
    const std::uint8_t* body = bytes.data() + 4 + 15 * 8 + 8;
    std::array<double, 2> q;
    std::memcpy(q.data(), body, sizeof q);
    positions.push_back(q);
  }
  return positions;
}
}  // namespace

TEST(Executor, NaNCommandsAreNotAppliedAndAreCounted) {
  const std::string xml =
      "<deployment name=\"nan\" duration=\"0.1\">\n<process name=\"p\">\n"
      "<component name=\"plant\" plugin=\"simbody_pendulum\"><param name=\"initial_position\" value=\"0.3 0\"/></component>\n"
      "<component name=\"source\" plugin=\"nan_source\"/>\n</process>\n</deployment>";
  ExecutorOptions options = quiet_local();
  options.builtin_plugins["nan_source"] = [] { return std::make_unique<SometimesNaN>(); };
  options.record_path = ::testing::TempDir() + "/nan.mcap";
  Executor executor(parse_deployment(xml, "nan.xml", "/tmp"), options);
  executor.setup();
  const RunResult result = executor.run();
  ASSERT_FALSE(result.failed) << result.failure;
  const auto reports = executor.reports();
  // 100 ticks, NaN published at ticks 3, 10, ..., post-applied one tick later: 14 rejected.
  EXPECT_EQ(reports[0].name, "plant");
  EXPECT_NE(reports[0].message.find("rejected (NaN or Inf value): holding the last valid one; 14 rejected so far"),
            std::string::npos) << reports[0].message;
  for (const auto& q : recorded_positions(options.record_path)) {
    EXPECT_TRUE(std::isfinite(q[0]) && std::isfinite(q[1]));
  }
}

TEST(Executor, ASwapAskedForATickLandsOnItAndTheRunIsReproducible) {
  // Two lockstep runs, each swapping the controller at tick 1500 (asked at tick 200 or later,
  // whenever the thread wakes): the swap lands on tick 1500 in both, the constant effort of
  // the new plugin starts exactly there, and the two records are bit-identical.
  std::string records[2];
  for (int run = 0; run < 2; ++run) {
    ExecutorOptions options = quiet_local();
    options.record_path = ::testing::TempDir() + "/scheduled_swap" + std::to_string(run) + ".mcap";
    options.max_ticks = 3000;
    Executor executor(load_deployment(source("deploy/pendulum_hold.xml")), options);
    executor.setup();
    msg::ExecutorReply reply;
    std::thread swapper([&] {
      while (executor.current_tick() < 200) std::this_thread::sleep_for(std::chrono::milliseconds(1));
      reply = executor.swap("controller",
                            std::string(FOOTHOLD_TEST_PLUGIN_DIR) + "/libfoothold_test_constant_effort.so", 1500);
    });
    const RunResult result = executor.run();
    swapper.join();
    ASSERT_FALSE(result.failed) << result.failure;
    ASSERT_TRUE(reply.accepted()) << reply.message();
    EXPECT_EQ(reply.applied_tick(), 1500u);
    for (const auto& sample : read_record(options.record_path)) {
      if (sample.topic != "joint_command") continue;
      EXPECT_EQ(first_effort(sample.hex) == 0.25, sample.tick >= 1500) << "tick " << sample.tick;
    }
    records[run] = read_file(options.record_path);
  }
  EXPECT_EQ(records[0], records[1]);
}

TEST(Executor, SwapHandsTheSavedStateOver) {
  // Replace the running plant by a fresh instance of the same plugin: with its saved state
  // (q, u, held torque) it continues the motion instead of restarting from its initial pose.
  ExecutorOptions options = quiet_local();
  options.record_path = ::testing::TempDir() + "/handover.mcap";
  options.max_ticks = 20000;
  Executor executor(load_deployment(source("deploy/pendulum_hold.xml")), options);
  executor.setup();
  msg::ExecutorReply reply;
  std::thread swapper([&] {
    while (executor.current_tick() < 300) std::this_thread::sleep_for(std::chrono::milliseconds(1));
    reply = executor.swap("plant", "simbody_pendulum");
  });
  const RunResult result = executor.run();
  swapper.join();
  ASSERT_FALSE(result.failed) << result.failure;
  ASSERT_TRUE(reply.accepted()) << reply.message();
  EXPECT_NE(reply.message().to_string().find("(state handed over)"), std::string::npos) << reply.message();
  const auto q = recorded_positions(options.record_path);
  ASSERT_EQ(q.size(), 20000u);
  const std::uint64_t at = reply.applied_tick();
  // No jump at the swap: the step across it is like its neighbours (1 ms of motion).
  const double across = std::fabs(q[at][0] - q[at - 1][0]);
  const double before = std::fabs(q[at - 1][0] - q[at - 2][0]);
  EXPECT_LT(across, 3 * before + 1e-9) << "tick " << at;
  EXPECT_GT(std::fabs(q[at][0] - 1.0), 1e-3);   // not back at the initial 1.0 rad
}

TEST(Executor, AComponentRunsAtADivisorOfTheBasePeriod) {
  const std::string xml =
      "<deployment name=\"divisor\" period=\"0.001\" duration=\"0.5\">\n<process name=\"p\">\n"
      "<component name=\"plant\" plugin=\"simbody_pendulum\"><param name=\"initial_position\" value=\"0.3 0\"/></component>\n"
      "<component name=\"pd\" plugin=\"joint_pd\" period=\"0.005\"><param name=\"joints\" value=\"2\"/></component>\n"
      "</process>\n</deployment>";
  ExecutorOptions options = quiet_local();
  options.record_path = ::testing::TempDir() + "/divisor.mcap";
  Executor executor(parse_deployment(xml, "divisor.xml", "/tmp"), options);
  executor.setup();
  const RunResult result = executor.run();
  ASSERT_FALSE(result.failed) << result.failure;
  int states = 0, commands = 0;
  for (const auto& sample : read_record(options.record_path)) {
    if (sample.topic == "robot_state") ++states;
    if (sample.topic == "joint_command") {
      EXPECT_EQ(sample.tick % 5, 0u) << "the controller ran off its period";
      ++commands;
    }
  }
  EXPECT_EQ(states, 500);
  EXPECT_EQ(commands, 100);
  const auto reports = executor.reports();
  EXPECT_EQ(reports[1].updates, 100u);
  EXPECT_EQ(reports[1].divisor, 5);
}

namespace {
/// Publishes a fixed two-level problem with an effort output map (and NaN on tick 3).
class ProblemSource final : public Component {
 public:
  void declare(Declarations& d) override { d.output(out_, "hqp_problem"); }
  UpdateStatus update(const Tick& tick) noexcept override {
    msg::HqpProblem& p = out_.sample();
    p.num_variables(2);
    p.levels().resize(2);
    p.levels()[0].first_row(0);
    p.levels()[0].row_count(1);
    p.levels()[0].name("sum");
    p.levels()[1].first_row(1);
    p.levels()[1].row_count(1);
    p.levels()[1].name("first");
    // level 0: x1 + x2 = 1; level 1: x1 = 2  ->  x = (2, -1)
    p.a() = {1.0, 1.0, tick.index == 3 ? std::nan("") : 1.0, 0.0};
    p.lower() = {1.0, 2.0};
    p.upper() = {1.0, 2.0};
    p.equality() = {true, true};
    p.output_kind(msg::OUTPUT_JOINT_EFFORT);
    p.output_size(2);
    p.y0() = {0.5, 0.0};
    p.y_matrix() = {1.0, 1.0, 1.0, -1.0};   // y = (0.5 + x1 + x2, x1 - x2) = (1.5, 3)
    p.output2_size(0);
    out_.publish();
    return UpdateStatus::ok;
  }

 private:
  OutputPort<msg::HqpProblem> out_;
};
}  // namespace

TEST(HqpSolverComponent, SolvesAndAppliesTheOutputMapAndRejectsNaN) {
  const std::string xml =
      "<deployment name=\"hqp\" duration=\"0.01\">\n<process name=\"p\">\n"
      "<component name=\"source\" plugin=\"problem_source\"/>\n"
      "<component name=\"solver\" plugin=\"hqp_cascade\"/>\n</process>\n</deployment>";
  ExecutorOptions options = quiet_local();
  options.builtin_plugins["problem_source"] = [] { return std::make_unique<ProblemSource>(); };
  options.record_path = ::testing::TempDir() + "/hqp.mcap";
  Executor executor(parse_deployment(xml, "hqp.xml", "/tmp"), options);
  executor.setup();
  const RunResult result = executor.run();
  ASSERT_FALSE(result.failed) << result.failure;
  int commands = 0, solutions = 0;
  for (const auto& sample : read_record(options.record_path)) {
    if (sample.topic == "hqp_solution") ++solutions;
    if (sample.topic != "joint_command") continue;
    ++commands;
    EXPECT_NE(sample.tick, 3u) << "a command was published for the NaN problem";
    EXPECT_NEAR(first_effort(sample.hex), 1.5, 1e-12);
  }
  EXPECT_EQ(solutions, 10);   // every problem answered, the NaN one with invalid_input
  EXPECT_EQ(commands, 9);
  const auto reports = executor.reports();
  EXPECT_NE(reports[1].message.find("problem of tick 3 rejected"), std::string::npos)
      << reports[1].message;
}

namespace {
/// Sends one walking command (0.2 m/s forward) from tick 0 on.
class ForwardCommand final : public Component {
 public:
  void declare(Declarations& d) override { d.output(out_, "walking_command"); }
  UpdateStatus update(const Tick&) noexcept override {
    msg::WalkingCommand& c = out_.sample();
    c.forward_velocity(0.2);
    c.lateral_velocity(0.0);
    c.yaw_rate(0.0);
    c.walk(true);
    out_.publish();
    return UpdateStatus::ok;
  }

 private:
  OutputPort<msg::WalkingCommand> out_;
};

/// Keeps the CoM x position and the phases of the walking references it reads.
struct WalkLog {
  std::vector<double> com_x;
  int single_support_ticks = 0;
};
class WalkProbe final : public Component {
 public:
  explicit WalkProbe(WalkLog& log) : log_(log) {}
  void declare(Declarations& d) override { d.input(in_, "walking_reference"); }
  UpdateStatus update(const Tick&) noexcept override {
    const msg::WalkingReference* r = in_.get();
    if (!r || !in_.fresh()) return UpdateStatus::error;   // the reference comes every tick
    log_.com_x.push_back(r->com_position()[0]);            // reserved: no allocation here
    log_.single_support_ticks += r->phase() != msg::SUPPORT_DOUBLE;
    return UpdateStatus::ok;
  }

 private:
  WalkLog& log_;
  InputPort<msg::WalkingReference> in_;
};
}  // namespace

// Without a robot description, the generator's robot numbers must be given: an error names
// the first one missing, before the first tick; given them all, no robot is needed.
TEST(PatternGeneratorComponent, WithoutARobotItsStanceMustBeGivenAndTheErrorNamesIt) {
  const auto deployment = [](const std::string& params) {
    return "<deployment name=\"pg\" period=\"0.001\" duration=\"0.01\">\n<process name=\"p\">\n"
           "<component name=\"pattern_generator\" plugin=\"herdt_pattern_generator\">" + params +
           "</component>\n</process>\n</deployment>";
  };
  Executor bare(parse_deployment(deployment(""), "pg.xml", "/tmp"), quiet_local());
  try {
    bare.setup();
    FAIL() << "a generator without a robot or its stance was configured";
  } catch (const std::exception& error) {
    const std::string what = error.what();
    EXPECT_NE(what.find("'right_sole'"), std::string::npos) << what;
    EXPECT_NE(what.find("'robot'"), std::string::npos) << what;
  }
  Executor given(parse_deployment(deployment("<param name=\"right_sole\" value=\"-0.08 0.11 -0.045 0.07\"/>"
                                             "<param name=\"com_height\" value=\"0.8\"/>"
                                             "<param name=\"standing_feet_distance\" value=\"0.19\"/>"
                                             "<param name=\"initial_right_foot\" value=\"0 -0.095 0\"/>"),
                                  "pg.xml", "/tmp"),
                 quiet_local());
  given.setup();
  EXPECT_FALSE(given.run().failed);
}

TEST(PatternGeneratorComponent, WalksAtTheCommandedVelocityInALockstepRun) {
  const std::string xml =
      "<deployment name=\"walk\" period=\"0.001\" duration=\"10\">\n<process name=\"p\">\n"
      "<component name=\"command\" plugin=\"forward_command\"/>\n"
      "<component name=\"pattern_generator\" plugin=\"herdt_pattern_generator\">\n"
      "<param name=\"robot\" value=\"" + source("sim/robots/hrp2/robot.xml") + "\"/></component>\n"
      "<component name=\"probe\" plugin=\"walk_probe\"/>\n</process>\n</deployment>";
  WalkLog log;
  log.com_x.reserve(10000);
  ExecutorOptions options = quiet_local();
  options.builtin_plugins["forward_command"] = [] { return std::make_unique<ForwardCommand>(); };
  options.builtin_plugins["walk_probe"] = [&log] { return std::make_unique<WalkProbe>(log); };
  Executor executor(parse_deployment(xml, "walk.xml", "/tmp"), options);
  executor.setup();
  const RunResult result = executor.run();
  ASSERT_FALSE(result.failed) << result.failure;
  ASSERT_EQ(log.com_x.size(), 10000u);
  // Steady walking over the last 4 s (5 steps of 0.8 s): mean CoM velocity within 5 %.
  const double mean_velocity = (log.com_x[9999] - log.com_x[5999]) / 4.0;
  EXPECT_NEAR(mean_velocity, 0.2, 0.01);
  EXPECT_GT(log.single_support_ticks, 5000);   // it steps (0.7 s of every 0.8 s in single support)
}
