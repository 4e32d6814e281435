// The controller's tick on the HRP-2-class robot (36 DoF): the walking stack's build (model,
// decoupled dynamics, levels) and the HQP solve of its problem, standing on 8 contact points
// and in single support (4 points + the swing-foot level); and the real-time factor of the
// whole walk_obstacles deployment in lockstep, one process, without DDS.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <vector>
#include <map>

#include "foothold/hqp/cascade.hpp"
#include "foothold/hqp/hcod.hpp"
#include "foothold/hqp/solution.hpp"
#include "foothold/model/robot_description.hpp"
#include "foothold/model/robot_model.hpp"
#include "foothold/plant/plant_core.hpp"
#include "foothold/runtime/executor.hpp"
#include "foothold/stack/walking_stack.hpp"

using namespace foothold;

namespace {

const std::string kSource = FOOTHOLD_SOURCE_DIR;
// The walking deployments' rotor inertias (deploy/walk_obstacles.xml).
const std::vector<double> kRotor = {0.3, 0.3, 0.05, 0.05, 0.2, 0.2, 0.1, 0.1, 0.01, 0.01, 0.01,
                                    0.2, 0.2, 0.1, 0.1, 0.01, 0.01, 0.01, 0.3, 0.3, 0.3, 0.3,
                                    0.3, 0.3, 0.3, 0.3, 0.3, 0.3, 0.3, 0.3};

/// The stack's defaults with HRP-2's feet and waist, from its robot description.
stack::WalkingStackParameters hrp2_parameters() {
  const model::RobotDescription robot = model::read_robot_description(kSource + "/sim/robots/hrp2/robot.xml");
  stack::WalkingStackParameters parameters;
  parameters.take_robot(robot);
  return parameters;
}

struct Robot {
  model::RobotModel model = model::load_with_rotor_inertia(kSource + "/sim/robots/hrp2/hrp2.urdf", kRotor);
  Eigen::VectorXd q, v;
  Robot() {
    const std::string posture = kSource + "/sim/robots/hrp2/half_sitting.txt";
    q = model::posture_configuration(model, model::read_posture(posture), posture);
    v = Eigen::VectorXd::Zero(model.nv());
  }
};

template <class Solver>
void ControllerTick(benchmark::State& state) {
  const bool single_support = state.range(0) != 0;
  Robot robot;
  stack::WalkingStack stack(robot.model, hrp2_parameters());
  stack.update(0.0, robot.q, robot.v, nullptr, nullptr);
  stack::WalkingTarget target;
  target.com = stack.com();
  target.swing_foot = 0;
  target.has_landing[0] = true;
  target.landing[0].translation() = stack.foot_placement(0).translation + Eigen::Vector3d(0.15, 0, -0.105);
  target.landing_time[0] = 1e6;   // a swing that lasts for the whole benchmark
  Solver solver;
  hqp::HqpSolution solution;
  double t = 0.001;
  for (auto _ : state) {
    stack.update(t, robot.q, robot.v, single_support ? &target : nullptr, nullptr);
    solver.solve(stack.problem(), solution);   // warm-started from the previous tick
    benchmark::DoNotOptimize(solution.x.data());
    t += 0.001;
  }
  state.counters["contact_points"] = stack.contact_points();
  state.counters["variables"] = stack.problem().num_variables;
  state.counters["levels"] = static_cast<double>(stack.problem().levels.size());
  if (solution.status != hqp::HqpStatus::optimal) state.SkipWithError(solution.message.c_str());
}

void StackBuildOnly(benchmark::State& state) {
  Robot robot;
  stack::WalkingStack stack(robot.model, hrp2_parameters());
  double t = 0.0;
  for (auto _ : state) {
    stack.update(t, robot.q, robot.v, nullptr, nullptr);
    benchmark::DoNotOptimize(stack.problem().levels.data());
    t += 0.001;
  }
}

void WalkObstaclesRealTimeFactor(benchmark::State& state) {
  const std::uint64_t ticks = 6000;   // 6 s: standing, then the first steps over obstacles
  double simulated = 0.0, wall = 0.0;
  for (auto _ : state) {
    runtime::Deployment deployment = runtime::load_deployment(kSource + "/deploy/walk_obstacles.xml");
    for (auto& process : deployment.processes)
      for (auto& component : process.components)
        if (component.name == "recorder") component.parameters["output"] = {"", 0};
    runtime::ExecutorOptions options;
    options.use_dds = false;
    options.verbose = false;
    options.max_ticks = ticks;
    // The controller's tick as one figure: from the start of the stack's update to the end of
    // the solver's, message hand-over included, every tick of the walk.
    std::vector<double> controller_ticks;
    controller_ticks.reserve(ticks);
    std::chrono::steady_clock::time_point stack_start;
    options.update_observer = [&](const std::string& component, bool before) {
      if (component == "stack" && before) stack_start = std::chrono::steady_clock::now();
      if (component == "solver" && !before)
        controller_ticks.push_back(
            std::chrono::duration<double>(std::chrono::steady_clock::now() - stack_start).count());
    };
    runtime::Executor executor(deployment, options);
    executor.setup();
    const auto start = std::chrono::steady_clock::now();
    const runtime::RunResult result = executor.run();
    wall += std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    simulated += static_cast<double>(result.ticks) * 0.001;
    if (result.failed || result.stopped_by != "duration") state.SkipWithError(result.verdict.c_str());
    // The controller's tick along the real walk (varying states and contact sets), from the
    // executor's own update-time histograms: the stack and the solver, p50 and p99 each.
    for (const auto& report : executor.reports()) {
      if (report.name != "stack" && report.name != "solver") continue;
      state.counters[report.name + "_p50_us"] = report.update_p50 * 1e6;
      state.counters[report.name + "_p99_us"] = report.update_p99 * 1e6;
      state.counters[report.name + "_max_us"] = report.update_max * 1e6;
    }
    if (controller_ticks.size() != result.ticks) state.SkipWithError("stack or solver skipped ticks");
    std::sort(controller_ticks.begin(), controller_ticks.end());
    const auto quantile = [&](double q) {
      return controller_ticks[static_cast<std::size_t>(q * static_cast<double>(controller_ticks.size() - 1))];
    };
    state.counters["controller_tick_p50_us"] = quantile(0.5) * 1e6;
    state.counters["controller_tick_p99_us"] = quantile(0.99) * 1e6;
    state.counters["controller_tick_max_us"] = controller_ticks.back() * 1e6;
  }
  state.counters["real_time_factor"] = simulated / wall;
}

}  // namespace

BENCHMARK_TEMPLATE(ControllerTick, hqp::HcodSolver)->ArgName("single_support")->Arg(0)->Arg(1)->Unit(benchmark::kMicrosecond);
BENCHMARK_TEMPLATE(ControllerTick, hqp::CascadeHqpSolver)->ArgName("single_support")->Arg(0)->Arg(1)->Unit(benchmark::kMicrosecond);
BENCHMARK(StackBuildOnly)->Unit(benchmark::kMicrosecond);
BENCHMARK(WalkObstaclesRealTimeFactor)->Iterations(1)->Unit(benchmark::kMillisecond);
BENCHMARK_MAIN();
