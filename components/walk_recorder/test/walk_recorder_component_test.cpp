// walking_script and walk_recorder as plugins in an executor (lockstep, no DDS), with a stand-in
// for the walking task stack: what walking_script publishes and when, the files and the
// summary the recorder leaves at the end of a run (also one ended by a fall), and the
// configure-time errors of both.
#include <gtest/gtest.h>

#include <sys/stat.h>
#include <unistd.h>

#include <fstream>
#include <iterator>
#include <memory>
#include <string>
#include <vector>

#include "foothold/runtime/executor.hpp"

using namespace foothold;
using namespace foothold::runtime;

namespace {

constexpr double kPeriod = 0.01;

struct CommandSeen {
  std::uint64_t tick;
  bool walk;
  double forward;
};

// Records every fresh walking_command sample.
class CommandProbe final : public Component {
 public:
  explicit CommandProbe(std::vector<CommandSeen>& seen) : seen_(seen) {}
  void declare(Declarations& d) override { d.input(in_, "walking_command", InputOptions{0, false}); }
  UpdateStatus update(const Tick& tick) noexcept override {
    if (in_.get() && in_.fresh())
      seen_.push_back({tick.index, in_.get()->walk(), in_.get()->forward_velocity()});
    return UpdateStatus::ok;
  }

 private:
  std::vector<CommandSeen>& seen_;
  InputPort<msg::WalkingCommand> in_;
};

// Stands in for the walking task stack: the CoM moves along x at 0.1 m/s with its reference
// 1 cm to the left; `walking` follows the last walking_command. Falls (stop_run) at
// `fall_tick` when it is not 0.
class FakeStack final : public Component {
 public:
  explicit FakeStack(std::uint64_t fall_tick) : fall_tick_(fall_tick) {}
  void declare(Declarations& d) override {
    d.input(command_in_, "walking_command", InputOptions{0, false});
    d.output(status_out_, "walking_status");
  }
  UpdateStatus update(const Tick& tick) noexcept override {
    if (fall_tick_ != 0 && tick.index == fall_tick_) {
      report("fell");
      return UpdateStatus::stop_run;
    }
    msg::WalkingStatus& s = status_out_.sample();
    s.walking(command_in_.get() && command_in_.get()->walk());
    s.com_measured({0.1 * tick.time, 0.0, 0.8});
    s.com_reference({0.1 * tick.time, 0.01, 0.8});
    for (msg::FootStatus* foot : {&s.left(), &s.right()}) {
      foot->mode(msg::FOOT_SUPPORT);
      foot->contact_points(4);
      foot->measured().position({0.1 * tick.time, foot == &s.left() ? 0.1 : -0.1, 0.1});
      foot->reference().position(foot->measured().position());
    }
    s.steps(tick.index / 20);
    status_out_.publish();
    return UpdateStatus::ok;
  }

 private:
  std::uint64_t fall_tick_;
  InputPort<msg::WalkingCommand> command_in_;
  OutputPort<msg::WalkingStatus> status_out_;
};

std::string make_folder(const std::string& name) {
  const std::string folder = testing::TempDir() + "walk_recorder_test_" + name + "_" +
                             std::to_string(::getpid());
  ::mkdir(folder.c_str(), 0755);
  return folder;
}

std::string read_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

bool exists(const std::string& path) {
  struct stat info {};
  return ::stat(path.c_str(), &info) == 0;
}

ComponentConfig component(const std::string& name, const std::string& plugin,
                          std::map<std::string, std::string> parameters = {}) {
  ComponentConfig c;
  c.name = name;
  c.plugin = plugin;
  c.process = "main";
  for (const auto& [key, value] : parameters) c.parameters[key] = ParameterValue{value, 0};
  return c;
}

struct Scenario {
  std::string schedule = "0.2 0.3 0 0.1; 0.6 0 0 0";
  std::string stop_at = "0.8";
  std::string output;
  std::string duration_hint = "1.0";
  std::uint64_t fall_tick = 0;
};

// An executor running script -> stack -> recorder (and the probe) for 1 s.
std::unique_ptr<Executor> make_executor(const Scenario& run, std::vector<CommandSeen>& seen) {
  Deployment deployment;
  deployment.name = "walk_recorder_test";
  deployment.period = kPeriod;
  deployment.duration = 1.0;
  ProcessConfig process;
  process.name = "main";
  process.components = {
      component("script", "walking_script", {{"schedule", run.schedule}, {"stop_at", run.stop_at}}),
      component("probe", "command_probe"), component("stack", "fake_stack"),
      component("recorder", "walk_recorder",
                {{"output", run.output}, {"duration_hint", run.duration_hint}})};
  deployment.processes.push_back(process);
  ExecutorOptions options;
  options.use_dds = false;
  options.verbose = false;
  options.plugin_dirs = {FOOTHOLD_PLUGIN_DIR};
  options.builtin_plugins["command_probe"] = [&seen] { return std::make_unique<CommandProbe>(seen); };
  const std::uint64_t fall_tick = run.fall_tick;
  options.builtin_plugins["fake_stack"] = [fall_tick] { return std::make_unique<FakeStack>(fall_tick); };
  return std::make_unique<Executor>(deployment, options);
}

// Sets up, runs and destroys an executor (the recorder writes when it is destroyed); returns
// what the run printed on stdout.
std::string run_to_the_end(const Scenario& run, std::vector<CommandSeen>& seen, RunResult& result) {
  testing::internal::CaptureStdout();
  {
    auto executor = make_executor(run, seen);
    executor->setup();
    result = executor->run();
  }
  return testing::internal::GetCapturedStdout();
}

std::string setup_error(const Scenario& run) {
  std::vector<CommandSeen> seen;
  try {
    make_executor(run, seen)->setup();
  } catch (const std::exception& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST(WalkingScriptComponent, PublishesAtTheFirstTickAndAtEverySegmentChangeOnly) {
  Scenario run;
  std::vector<CommandSeen> seen;
  RunResult result;
  run_to_the_end(run, seen, result);
  ASSERT_FALSE(result.failed) << result.failure;
  // Stand until 0.2 s, walk at 0.3 m/s until 0.6 s, the all-zero segment, stop_at 0.8 s.
  ASSERT_EQ(seen.size(), 4u);
  EXPECT_EQ(seen[0].tick, 0u);
  EXPECT_FALSE(seen[0].walk);
  EXPECT_EQ(seen[1].tick, 20u);
  EXPECT_TRUE(seen[1].walk);
  EXPECT_DOUBLE_EQ(seen[1].forward, 0.3);
  EXPECT_EQ(seen[2].tick, 60u);
  EXPECT_FALSE(seen[2].walk);
  EXPECT_EQ(seen[3].tick, 80u);
  EXPECT_FALSE(seen[3].walk);
}

TEST(WalkRecorderComponent, WritesTheFilesAndTheSummaryAtTheEndOfTheRun) {
  Scenario run;
  run.output = make_folder("end") + "/run";
  std::vector<CommandSeen> seen;
  RunResult result;
  const std::string printed = run_to_the_end(run, seen, result);
  ASSERT_FALSE(result.failed) << result.failure;
  EXPECT_EQ(result.ticks, 100u);

  const std::string summary = read_file(run.output + "_summary.txt");
  EXPECT_NE(printed.find(summary), std::string::npos) << printed;
  EXPECT_NE(summary.find("duration            1.000 s (100 ticks"), std::string::npos) << summary;
  EXPECT_NE(summary.find("planned duration    1.000 s: ran to the end"), std::string::npos);
  EXPECT_NE(summary.find("walking             40 of 100 ticks"), std::string::npos) << summary;
  EXPECT_NE(summary.find("steps               4\n"), std::string::npos) << summary;
  // The reference is 1 cm to the left at every tick.
  EXPECT_NE(summary.find("CoM error, walking  RMS 0.0100 m, max 0.0100 m in the plane over 40 "
                         "ticks"), std::string::npos) << summary;
  EXPECT_NE(summary.find("CoM error, all      RMS 0.0100 m, max 0.0100 m in the plane over 100 "
                         "ticks"), std::string::npos) << summary;

  const std::string csv = read_file(run.output + ".csv");
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 101);  // header + one row per tick
  for (const char* figure : {"_com.png", "_right_foot.png", "_left_foot.png"})
    EXPECT_EQ(read_file(run.output + figure).compare(0, 8, "\x89PNG\r\n\x1a\n"), 0) << figure;
}

TEST(WalkRecorderComponent, ARunEndedByAFallIsReportedAsEndedEarly) {
  Scenario run;
  run.output = make_folder("fall") + "/run";
  run.fall_tick = 50;
  std::vector<CommandSeen> seen;
  RunResult result;
  run_to_the_end(run, seen, result);
  EXPECT_EQ(result.verdict, "fell");
  const std::string summary = read_file(run.output + "_summary.txt");
  EXPECT_NE(summary.find("ended at t = 0.490 s of planned 1.000 s"), std::string::npos) << summary;
}

TEST(WalkRecorderComponent, WithoutOutputItOnlyPrintsTheSummary) {
  Scenario run;  // output ""
  std::vector<CommandSeen> seen;
  RunResult result;
  const std::string printed = run_to_the_end(run, seen, result);
  EXPECT_NE(printed.find("[recorder] walk summary"), std::string::npos) << printed;
  EXPECT_EQ(printed.find("wrote"), std::string::npos) << printed;
}

TEST(WalkRecorderComponent, SetUpAndTornDownWithoutARunItWritesNothing) {
  Scenario run;
  run.output = make_folder("check") + "/run";
  std::vector<CommandSeen> seen;
  testing::internal::CaptureStdout();
  make_executor(run, seen)->setup();  // what `foothold check` does
  EXPECT_EQ(testing::internal::GetCapturedStdout(), "");
  EXPECT_FALSE(exists(run.output + ".csv"));
}

TEST(WalkRecorderComponent, AnUnwritableOutputFolderFailsAtConfigureNamingIt) {
  Scenario run;
  run.output = make_folder("bad") + "/no_such_folder/run";
  const std::string error = setup_error(run);
  EXPECT_NE(error.find("parameter 'output': output folder '" + make_folder("bad") +
                       "/no_such_folder' (of '" + run.output + "'): No such file or directory"),
            std::string::npos)
      << error;
}

TEST(WalkingScriptComponent, ABadScheduleFailsAtConfigureNamingTheSegment) {
  Scenario run;
  run.schedule = "0 0 0 0; 1 0.2 0";
  const std::string error = setup_error(run);
  EXPECT_NE(error.find("parameter 'schedule': segment 2 (\"1 0.2 0\"): 3 values; expected 4"),
            std::string::npos)
      << error;
}
