// The paper's control loop on the standing robot: simbody_plant -> dynamic_task_stack ->
// hqp_cascade (torques of eq. 8) -> simbody_plant, all real components in one lockstep run.
// The robot must hold its waist height and CoM, and the solver must find optimal solutions.
#include <gtest/gtest.h>

#include <functional>
#include <thread>

#include <Eigen/Core>

#include "foothold/runtime/executor.hpp"
#include "test_support.hpp"

using namespace foothold;
using namespace foothold::runtime;

namespace {
struct StandLog {
  double first_height = 0, last_height = 0, max_xy_drift = 0;
  Eigen::Vector2d first_xy = Eigen::Vector2d::Zero();
  int states = 0, non_optimal = 0, solutions = 0;
};
class StandProbe final : public Component {
 public:
  explicit StandProbe(StandLog& log) : log_(log) {}
  void declare(Declarations& d) override {
    d.input(state_, "robot_state");
    d.input(solution_, "hqp_solution");
  }
  UpdateStatus update(const Tick&) noexcept override {
    if (const msg::RobotState* s = state_.get(); s && state_.fresh()) {
      const auto& p = s->base_pose().position();
      if (log_.states++ == 0) {
        log_.first_height = p[2];
        log_.first_xy = {p[0], p[1]};
      }
      log_.last_height = p[2];
      log_.max_xy_drift = std::max(log_.max_xy_drift, (Eigen::Vector2d(p[0], p[1]) - log_.first_xy).norm());
    }
    if (const msg::HqpSolution* x = solution_.get(); x && solution_.fresh()) {
      ++log_.solutions;
      log_.non_optimal += x->status() != msg::HQP_OPTIMAL;
    }
    return UpdateStatus::ok;
  }

 private:
  StandLog& log_;
  InputPort<msg::RobotState> state_;
  InputPort<msg::HqpSolution> solution_;
};
}  // namespace

/// Runs deploy/stand_inverse_dynamics.xml for `ticks` with a probe; `during` (optional) runs
/// on another thread while the executor runs.
struct StandRun {
  StandLog log;
  RunResult result;
  std::string solver_plugin;
};
StandRun run_standing(std::uint64_t ticks, const std::function<void(Executor&)>& during = {}) {
  StandRun run;
  const test::ProbedRun probed = test::run_with_probe(
      load_deployment(test::source("deploy/stand_inverse_dynamics.xml")), ticks,
      [&run] { return std::make_unique<StandProbe>(run.log); }, during);
  run.result = probed.result;
  run.solver_plugin = probed.reports[2].plugin;
  return run;
}

TEST(InverseDynamicsStand, TheStackHoldsTheRobotStandingForFiveSeconds) {
  const StandRun run = run_standing(5000);
  ASSERT_FALSE(run.result.failed) << run.result.failure;
  EXPECT_EQ(run.result.stopped_by, "duration") << run.result.verdict;   // no fall
  EXPECT_EQ(run.log.states, 5000);
  EXPECT_EQ(run.log.solutions, 5000);
  EXPECT_EQ(run.log.non_optimal, 0);
  EXPECT_NEAR(run.log.last_height, run.log.first_height, 0.005);
  EXPECT_LT(run.log.max_xy_drift, 0.005);
}

TEST(InverseDynamicsStand, TheSolverSwapsFromCascadeToHcodMidRunWithoutATickMissed) {
  msg::ExecutorReply reply;
  const StandRun run = run_standing(4000, [&reply](Executor& executor) {
    while (executor.current_tick() < 1000) std::this_thread::sleep_for(std::chrono::milliseconds(1));
    reply = executor.swap("solver", "hqp_hcod");
  });
  ASSERT_FALSE(run.result.failed) << run.result.failure;
  ASSERT_TRUE(reply.accepted()) << reply.message();
  EXPECT_NE(reply.message().to_string().find("(state handed over)"), std::string::npos)
      << reply.message();   // the warm start travels with the swap
  EXPECT_LT(reply.applied_tick(), 4000u);
  EXPECT_EQ(run.result.stopped_by, "duration") << run.result.verdict;
  EXPECT_EQ(run.log.solutions, 4000);   // a solution at every tick, across the swap
  EXPECT_EQ(run.log.non_optimal, 0);
  EXPECT_NEAR(run.log.last_height, run.log.first_height, 0.005);
  EXPECT_EQ(run.solver_plugin, "hqp_hcod");
}
