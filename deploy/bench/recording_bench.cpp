// What recording costs: the 26 s obstacle walk (deploy/walk_obstacles.xml, lockstep) run by
// the `foothold` command as a child process, without and with `--record`, back to back.
// Reports the wall time (manual time, per run), the child's peak RSS and the file's size.
// Targets (issue 20): recording adds <= 10 % to the wall time; the file is <= 50 MB.
#include <benchmark/benchmark.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <string>
#include <vector>

#include "child_process.hpp"

namespace {

void walk(benchmark::State& state, bool record) {
  const std::string file = "/tmp/foothold_recording_bench.mcap";
  std::vector<std::string> words = {FOOTHOLD_COMMAND, "run", "--quiet"};
  if (record) words.insert(words.end(), {"--record", file});
  words.push_back(FOOTHOLD_SOURCE_DIR "/deploy/walk_obstacles.xml");
  double rss = 0.0;
  for (auto _ : state) {
    const foothold::bench::Child child = foothold::bench::run_child(words);
    if (child.status != 0) {
      state.SkipWithError("foothold run failed");
      return;
    }
    state.SetIterationTime(child.seconds);
    rss = std::max(rss, child.peak_rss_mb);
  }
  state.counters["peak_rss_MB"] = rss;
  if (record) {
    struct stat st {};
    stat(file.c_str(), &st);
    state.counters["file_MB"] = static_cast<double>(st.st_size) / 1e6;
    unlink(file.c_str());
  }
}

}  // namespace

BENCHMARK_CAPTURE(walk, without_recording, false)->UseManualTime()->Iterations(1)->Repetitions(3)
    ->Unit(benchmark::kSecond)->ReportAggregatesOnly(false);
BENCHMARK_CAPTURE(walk, with_recording, true)->UseManualTime()->Iterations(1)->Repetitions(3)
    ->Unit(benchmark::kSecond)->ReportAggregatesOnly(false);

BENCHMARK_MAIN();
