// What recording costs: the 26 s obstacle walk (deploy/walk_obstacles.xml, lockstep) run by
// the `foothold` command as a child process, without and with `--record`, back to back.
// Reports the wall time (manual time, per run), the child's peak RSS and the file's size.
// Targets (issue 20): recording adds <= 10 % to the wall time; the file is <= 50 MB.
#include <benchmark/benchmark.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <string>
#include <vector>

namespace {

struct Child {
  double seconds = 0.0;
  double peak_rss_mb = 0.0;
  int status = -1;
};

Child run(const std::vector<std::string>& words) {
  Child result;
  const auto start = std::chrono::steady_clock::now();
  const pid_t pid = fork();
  if (pid == 0) {
    std::vector<char*> argv;
    for (const auto& w : words) argv.push_back(const_cast<char*>(w.c_str()));
    argv.push_back(nullptr);
    if (!freopen("/dev/null", "w", stdout) || !freopen("/dev/null", "w", stderr)) _exit(126);
    execv(argv[0], argv.data());
    _exit(127);
  }
  int status = 0;
  rusage usage{};
  wait4(pid, &status, 0, &usage);
  result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  result.peak_rss_mb = static_cast<double>(usage.ru_maxrss) / 1024.0;
  result.status = status;
  return result;
}

void walk(benchmark::State& state, bool record) {
  const std::string file = "/tmp/foothold_recording_bench.mcap";
  std::vector<std::string> words = {FOOTHOLD_COMMAND, "run", "--quiet"};
  if (record) words.insert(words.end(), {"--record", file});
  words.push_back(FOOTHOLD_SOURCE_DIR "/deploy/walk_obstacles.xml");
  double rss = 0.0;
  for (auto _ : state) {
    const Child child = run(words);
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
