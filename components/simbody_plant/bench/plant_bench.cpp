// Real-time factor of the humanoid plant at a 1 kHz control period: simulated time per wall
// time while the HRP-2 model stands (joint PD in the loop) on flat ground and on the random
// obstacles scene. The counter `real_time_factor` is the figure to quote (Release build).
#include <benchmark/benchmark.h>

#include <chrono>
#include <string>
#include <vector>

#include "foothold/model/robot_description.hpp"
#include "foothold/model/robot_model.hpp"
#include "foothold/plant/plant_core.hpp"

namespace {

std::string source(const std::string& relative) { return std::string(FOOTHOLD_SOURCE_DIR) + "/" + relative; }

// Gains, rotor inertias and damping of deploy/stand_flat.xml (model joint order).
const std::vector<double> kKp = {3000, 3000, 100, 100, 400, 400, 150, 200, 10, 20, 5, 400, 400, 150, 200, 10,
                                 20, 5, 2000, 5000, 5000, 5000, 1500, 1500, 2000, 5000, 5000, 5000, 1500, 1500};
const std::vector<double> kKd = {40, 60, 2, 2, 8, 8, 3, 3, 0.2, 0.4, 0.1, 8, 8, 3, 3, 0.2,
                                 0.4, 0.1, 15, 60, 60, 60, 100, 100, 15, 60, 60, 60, 100, 100};
const std::vector<double> kRotor = {0.3, 0.3, 0.05, 0.05, 0.2, 0.2, 0.1, 0.1, 0.01, 0.01, 0.01, 0.2, 0.2, 0.1, 0.1,
                                    0.01, 0.01, 0.01, 0.3, 0.3, 0.3, 0.3, 0.3, 0.3, 0.3, 0.3, 0.3, 0.3, 0.3, 0.3};
const std::vector<double> kDamping = {2, 2, 0.5, 0.5, 0.5, 0.5, 0.5, 0.5, 0.5, 0.5, 0.5, 0.5, 0.5, 0.5, 0.5,
                                      0.5, 0.5, 0.5, 2, 2, 2, 2, 5, 5, 2, 2, 2, 2, 5, 5};

void stand(benchmark::State& bench, const std::string& scene_file) {
  using namespace foothold;
  plant::PlantOptions options;
  options.feet = model::read_robot_description(source("sim/robots/hrp2/robot.xml")).feet;
  options.initial_joints = model::read_posture(source("sim/robots/hrp2/half_sitting.txt"));
  options.rotor_inertia = kRotor;
  options.joint_damping = kDamping;
  plant::PlantCore core(source("sim/robots/hrp2/hrp2.urdf"), sim::load_scene(source(scene_file)), options);
  const int n = core.joint_count();
  std::vector<double> reference(static_cast<std::size_t>(n)), torque(static_cast<std::size_t>(n));
  for (int j = 0; j < n; ++j) reference[static_cast<std::size_t>(j)] = core.joint_position(j);
  const double period = 1e-3;
  std::uint64_t ticks = 0;
  const auto start = std::chrono::steady_clock::now();
  for (auto _ : bench) {
    for (int j = 0; j < n; ++j) {
      const auto k = static_cast<std::size_t>(j);
      torque[k] = kKp[k] * (reference[k] - core.joint_position(j)) - kKd[k] * core.joint_velocity(j);
    }
    core.set_torques(torque.data());
    ++ticks;
    core.step_to(static_cast<double>(ticks) * period);
  }
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  bench.counters["real_time_factor"] = static_cast<double>(ticks) * period / wall;
  bench.counters["base_height"] = core.base_position().z();   // 0.747 m: still standing
}

void BM_StandFlat(benchmark::State& bench) { stand(bench, "sim/scenes/flat.xml"); }
void BM_StandRandomObstacles(benchmark::State& bench) { stand(bench, "sim/scenes/random_obstacles.xml"); }

}  // namespace

BENCHMARK(BM_StandFlat)->Unit(benchmark::kMicrosecond)->Iterations(5000);
BENCHMARK(BM_StandRandomObstacles)->Unit(benchmark::kMicrosecond)->Iterations(5000);
BENCHMARK_MAIN();
