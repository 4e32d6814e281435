// Runs a command (the `foothold` binary) as a child process for the benchmarks that time
// whole runs: its wall time, peak RSS and exit status.
#pragma once

#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <string>
#include <vector>

namespace foothold::bench {

struct Child {
  double seconds = 0.0;
  double peak_rss_mb = 0.0;
  int status = -1;
};

/// Runs `words` (argv[0] a path), its output to /dev/null, and waits for it.
inline Child run_child(const std::vector<std::string>& words) {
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

}  // namespace foothold::bench
