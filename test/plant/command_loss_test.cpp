// The plant's safe command (command_loss.hpp) when the controller goes quiet, through the real
// plugins (simbody_plant, joint_pd) in lockstep without DDS: a gate between the PD and the
// plant forwards the PD's commands, stops for a while, then forwards again.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <string>

#include "foothold/plant/command_loss.hpp"
#include "foothold/runtime/executor.hpp"
#include "test_support.hpp"

using namespace foothold;
using namespace foothold::runtime;

TEST(CommandWatchdog, IsDueAfterTheTimeoutAndBeforeTheFirstCommand) {
  plant::CommandWatchdog watchdog;
  plant::CommandLossOptions options;
  options.timeout = 0.0025;
  options.bandwidth = 1.0 / (2.0 * M_PI);   // w = 1 rad/s: kp = I, kd = 2 zeta I
  watchdog.configure(options, {2.0, 0.5});
  EXPECT_TRUE(watchdog.due(0.001));          // nothing received yet
  EXPECT_FALSE(watchdog.command_applied(0.001));
  EXPECT_FALSE(watchdog.due(0.002));
  EXPECT_FALSE(watchdog.due(0.0035));        // 2.5 ms after the command: still current
  EXPECT_TRUE(watchdog.due(0.004));
  const double q[2] = {0.1, -0.2}, applied[2] = {5.0, -1.0};
  watchdog.engage(0.004, q, applied);
  EXPECT_EQ(watchdog.losses(), 1u);
  const double later_q[2] = {0.2, -0.2}, qd[2] = {1.0, 2.0};
  double tau[2];
  watchdog.safe_torques(later_q, qd, tau);
  EXPECT_NEAR(tau[0], 5.0 + 2.0 * (0.1 - 0.2) - 2.0 * 2.0 * 1.0, 1e-12);   // ff + kp e - kd qd
  EXPECT_NEAR(tau[1], -1.0 + 0.0 - 2.0 * 0.5 * 2.0, 1e-12);
  EXPECT_TRUE(watchdog.command_applied(0.01));   // ends the loss
  EXPECT_FALSE(watchdog.engaged());
  EXPECT_THROW(plant::parse_safe_command("brake"), std::invalid_argument);
}

namespace {

/// Forwards `pd_command` to `joint_command`, except during [quiet_from, quiet_until).
class Gate final : public Component {
 public:
  Gate(double quiet_from, double quiet_until) : from_(quiet_from), until_(quiet_until) {}
  void declare(Declarations& d) override {
    d.input(in_, "pd_command");
    d.output(out_, "joint_command");
  }
  void activate() override {
    out_.preallocate([](msg::JointCommand& c) { c.effort().reserve(msg::MAX_JOINTS); });
  }
  UpdateStatus update(const Tick& tick) noexcept override {
    const msg::JointCommand* command = in_.get();
    if (!command || (tick.time >= from_ - 1e-9 && tick.time < until_ - 1e-9)) return UpdateStatus::ok;
    out_.sample().mode(command->mode());
    out_.sample().effort() = command->effort();
    out_.publish();
    return UpdateStatus::ok;
  }

 private:
  double from_, until_;
  InputPort<msg::JointCommand> in_;
  OutputPort<msg::JointCommand> out_;
};

/// The lowest base height, and the largest base (m/s, rad/s) or joint speed, after `from`.
class Watch final : public Component {
 public:
  Watch(double from, double* lowest, double* fastest) : from_(from), lowest_(lowest), fastest_(fastest) {}
  void declare(Declarations& d) override { d.input(state_, "robot_state"); }
  UpdateStatus update(const Tick& tick) noexcept override {
    const msg::RobotState* s = state_.get();
    if (!s || tick.time < from_) return UpdateStatus::ok;
    *lowest_ = std::min(*lowest_, s->base_pose().position()[2]);
    const auto& v = s->base_linear_velocity();
    const auto& w = s->base_angular_velocity();
    *fastest_ = std::max({*fastest_, std::hypot(v[0], v[1], v[2]), std::hypot(w[0], w[1], w[2])});
    for (double qd : s->joint_velocity()) *fastest_ = std::max(*fastest_, std::abs(qd));
    return UpdateStatus::ok;
  }

 private:
  double from_;
  double* lowest_;
  double* fastest_;
  InputPort<msg::RobotState> state_;
};

struct QuietRun {
  RunResult result;
  std::string plant_message;
  double lowest = 1e9, fastest = 0.0;
};

/// stand_flat (plant | joint_pd) with the gate quiet over [from, until) and `kind` as the
/// plant's safe command; `until` <= 0: the gate is quiet from `from` to the end.
QuietRun stand_with_quiet_controller(double from, double until, const std::string& kind,
                                     std::uint64_t ticks) {
  Deployment deployment = load_deployment(test::source("deploy/stand_flat.xml"));
  ProcessConfig& control = deployment.processes.back();
  control.components.front().remaps["joint_command"] = "pd_command";
  ComponentConfig gate;
  gate.name = "gate";
  gate.plugin = "test_gate";
  gate.process = control.name;
  control.components.push_back(gate);
  ComponentConfig watch = gate;
  watch.name = "watch";
  watch.plugin = "test_watch";
  control.components.push_back(watch);
  deployment.processes.front().components.front().parameters["on_command_loss"] = {kind, 0};
  QuietRun run;
  ExecutorOptions options;
  options.use_dds = false;
  options.verbose = false;
  options.max_ticks = ticks;
  options.builtin_plugins["test_gate"] = [&] {
    return std::make_unique<Gate>(from, until > 0 ? until : 1e9);
  };
  options.builtin_plugins["test_watch"] = [&] {
    // Watched from the loss on; a plant without any controller from t = 1 s, after it settled.
    return std::make_unique<Watch>(from > 0 ? from : 1.0, &run.lowest, &run.fastest);
  };
  Executor executor(deployment, options);
  executor.setup();
  run.result = executor.run();
  for (const auto& report : executor.reports())
    if (report.name == "plant") run.plant_message = report.message;
  return run;
}

}  // namespace

// The PD holds the robot for 1 s, then goes quiet: from the third tick without a command the
// plant holds the posture it had, and the robot stays up for the 3 s that follow.
TEST(SafeCommand, HoldKeepsTheRobotStandingWhenTheControllerStops) {
  const QuietRun run = stand_with_quiet_controller(1.0, 0.0, "hold", 4000);
  ASSERT_FALSE(run.result.failed) << run.result.failure;
  EXPECT_EQ(run.result.verdict, "");
  // The last command was the one of tick 999 (t = 0.999 s), applied at t = 1.000 s; 1.001,
  // 1.002 and 1.003 are without; 1.003 is beyond the 2.5 ms timeout.
  EXPECT_NE(run.plant_message.find("no valid joint_command for 3.0 ms"), std::string::npos)
      << run.plant_message;
  EXPECT_NE(run.plant_message.find("safe command 'hold' from t = 1.003 s"), std::string::npos)
      << run.plant_message;
  EXPECT_GT(run.lowest, 0.70) << "the base sank";
  EXPECT_LT(run.fastest, 0.1) << "the robot moved";
}

// Without feed-forward and stiffness, the same quiet controller lets the robot sink.
TEST(SafeCommand, ZeroTorqueLetsTheRobotFall) {
  const QuietRun run = stand_with_quiet_controller(1.0, 0.0, "zero", 4000);
  EXPECT_LT(run.lowest, 0.6) << run.plant_message;
}

// Commands that come back are applied again, and the plant says so.
TEST(SafeCommand, CommandsApplyAgainWhenTheyComeBack) {
  const QuietRun run = stand_with_quiet_controller(1.0, 1.5, "hold", 3000);
  ASSERT_FALSE(run.result.failed) << run.result.failure;
  EXPECT_EQ(run.result.verdict, "");
  EXPECT_NE(run.plant_message.find("joint_command back after"), std::string::npos) << run.plant_message;
  EXPECT_NE(run.plant_message.find("(1 command losses so far)"), std::string::npos) << run.plant_message;
  EXPECT_GT(run.lowest, 0.70);
}

// A plant with no controller at all holds its initial posture (no feed-forward yet) from the
// first tick instead of applying nothing.
TEST(SafeCommand, APlantWithoutControllerHoldsFromTheFirstTick) {
  const QuietRun run = stand_with_quiet_controller(0.0, 0.0, "hold", 5000);
  EXPECT_NE(run.plant_message.find("no joint_command yet: safe command 'hold' from t = 0.001 s"),
            std::string::npos) << run.plant_message;
  EXPECT_EQ(run.result.verdict, "");
  EXPECT_GT(run.lowest, 0.70) << "the base sank";
  EXPECT_LT(run.fastest, 0.1) << "the robot moved";
  std::printf("no controller: lowest base %.3f m, fastest %.3f m/s or rad/s\n", run.lowest, run.fastest);
}
