// The lockstep obstacle walk (deploy/walk_obstacles.xml, 26 s simulated) in one process, in
// two (plant | controller: `foothold launch`) and in three (`launch --isolate solver`), with
// the cross-process edges through the shared-memory lockstep ring and through DDS
// (`--lockstep-link dds`), back to back. Each run is the `foothold` command as a child
// process; the wall time includes its start and configuration. Counters: the real-time factor
// (simulated / wall time) and the wall time per tick.
// Targets (issue 21): 2 processes >= 3x real time, 3 processes >= 2.5x.
#include <benchmark/benchmark.h>

#include <string>
#include <vector>

#include "child_process.hpp"

namespace {

constexpr double kSimulatedSeconds = 26.0;   // the deployment's duration
constexpr double kTicks = 26000.0;

void walk(benchmark::State& state, std::vector<std::string> options) {
  std::vector<std::string> words = {FOOTHOLD_COMMAND};
  words.insert(words.end(), options.begin(), options.end());
  words.push_back(FOOTHOLD_SOURCE_DIR "/deploy/walk_obstacles.xml");
  double seconds = 0.0;
  for (auto _ : state) {
    const foothold::bench::Child child = foothold::bench::run_child(words);
    if (child.status != 0) {
      state.SkipWithError("the walk failed");
      return;
    }
    state.SetIterationTime(child.seconds);
    seconds = child.seconds;
  }
  state.counters["realtime_factor"] = kSimulatedSeconds / seconds;
  state.counters["us_per_tick"] = seconds / kTicks * 1e6;
}

}  // namespace

#define FOOTHOLD_SPLIT(name, ...)                                                        \
  BENCHMARK_CAPTURE(walk, name, std::vector<std::string>{__VA_ARGS__})                   \
      ->UseManualTime()->Iterations(1)->Repetitions(3)->Unit(benchmark::kSecond)
FOOTHOLD_SPLIT(one_process, "run", "--quiet", "--no-progress");
FOOTHOLD_SPLIT(two_processes_ring, "launch", "--quiet");
FOOTHOLD_SPLIT(three_processes_ring, "launch", "--quiet", "--isolate", "solver");
FOOTHOLD_SPLIT(two_processes_dds, "launch", "--quiet", "--lockstep-link", "dds");
FOOTHOLD_SPLIT(three_processes_dds, "launch", "--quiet", "--isolate", "solver", "--lockstep-link", "dds");

BENCHMARK_MAIN();
