// MPC solve time per sample of the Herdt pattern generator (N = 16, two previewed steps),
// cold and warm-started, on the QPs of a real walk (straight, then turning, then side
// stepping). Counters p50_us / p99_us: per-sample percentiles (the machine is noisy: the
// median is the figure to quote).
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include "foothold/walking/pattern_generator.hpp"
#ifdef FOOTHOLD_SOURCE_DIR   // in the full tree, with the scene library
#include "foothold/sim/scene.hpp"
#include "foothold/walking/scene_ground.hpp"
#endif

namespace {

using foothold::walking::HerdtPatternGenerator;
using foothold::walking::PatternGeneratorParameters;
using foothold::walking::VelocityCommand;

// Advances the walk by one MPC sample (which solves it once, warm-started).
void next_sample(HerdtPatternGenerator& pg, double& time) {
  const PatternGeneratorParameters& p = pg.parameters();
  const int ticks = static_cast<int>(p.sampling_period / p.control_period + 0.5);
  for (int k = 0; k < ticks; ++k) {
    const double t = std::fmod(time, 24.0);
    pg.set_command(t < 8 ? VelocityCommand{0.2, 0, 0, true}
                         : t < 16 ? VelocityCommand{0.2, 0, 0.2, true}
                                  : VelocityCommand{0.0, 0.05, 0, true});
    pg.update();
    time += p.control_period;
  }
}

void report_percentiles(benchmark::State& state, std::vector<double>& durations) {
  if (durations.empty()) return;
  std::sort(durations.begin(), durations.end());
  state.counters["p50_us"] = durations[durations.size() / 2] * 1e6;
  state.counters["p99_us"] = durations[durations.size() * 99 / 100] * 1e6;
}

void solve_benchmark(benchmark::State& state, bool warm) {
  HerdtPatternGenerator pg{PatternGeneratorParameters{}};
  double time = 0.0;
  for (int k = 0; k < 30; ++k) next_sample(pg, time);  // walking
  std::vector<double> durations;
  durations.reserve(1 << 16);
  for (auto _ : state) {
    state.PauseTiming();
    next_sample(pg, time);
    state.ResumeTiming();
    const auto start = std::chrono::steady_clock::now();
    benchmark::DoNotOptimize(pg.solve_current_sample(warm));
    const auto stop = std::chrono::steady_clock::now();
    if (durations.size() < durations.capacity())
      durations.push_back(std::chrono::duration<double>(stop - start).count());
  }
  state.counters["variables"] = pg.num_variables();
  state.counters["inequalities"] = pg.num_inequalities();
  report_percentiles(state, durations);
}

void BM_MpcSolveCold(benchmark::State& state) { solve_benchmark(state, false); }
void BM_MpcSolveWarm(benchmark::State& state) { solve_benchmark(state, true); }

// One whole MPC sample as update() runs it: gait bookkeeping, QP build, warm solve, and the
// control ticks up to the next sample (20 at 5 ms).
void BM_MpcSampleUpdate(benchmark::State& state) {
  HerdtPatternGenerator pg{PatternGeneratorParameters{}};
  double time = 0.0;
  for (int k = 0; k < 30; ++k) next_sample(pg, time);
  for (auto _ : state) next_sample(pg, time);
}

#ifdef FOOTHOLD_SOURCE_DIR
// The same per sample with 3D footsteps on stairs (sim/scenes/stairs_8cm.xml, straight at
// 0.1 m/s, the plugin's defaults): the terrain under each planned step and the footstep
// search with its re-solves included. Counter: moved steps per sample.
void BM_MpcSampleUpdateOnStairs(benchmark::State& state) {
  PatternGeneratorParameters p;
  p.footstep_search_radius = 0.1;
  const foothold::walking::SceneGround ground(
      foothold::sim::load_scene(std::string(FOOTHOLD_SOURCE_DIR) + "/sim/scenes/stairs_8cm.xml"), p.right_sole,
      0.01, 0.005, 0.35);
  HerdtPatternGenerator pg{p};
  pg.set_ground_model(&ground);
  const int ticks = static_cast<int>(p.sampling_period / p.control_period + 0.5);
  double time = 0.0;
  std::uint64_t samples = 0;
  for (auto _ : state) {
    if (time > 30.0) {   // past the stairs: back to the start
      state.PauseTiming();
      pg.reset(foothold::walking::FootPose{Eigen::Vector2d(0.0093, -0.095), 0.0});
      time = 0.0;
      state.ResumeTiming();
    }
    for (int k = 0; k < ticks; ++k) {
      pg.set_command(VelocityCommand{0.1, 0, 0, true});
      pg.update();
      time += p.control_period;
    }
    ++samples;
  }
  state.counters["moved_per_sample"] = static_cast<double>(pg.moved_steps()) / static_cast<double>(samples);
}
#endif

}  // namespace

BENCHMARK(BM_MpcSolveCold)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_MpcSolveWarm)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_MpcSampleUpdate)->Unit(benchmark::kMicrosecond);
#ifdef FOOTHOLD_SOURCE_DIR
BENCHMARK(BM_MpcSampleUpdateOnStairs)->Unit(benchmark::kMicrosecond);
#endif
BENCHMARK_MAIN();
