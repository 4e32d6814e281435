// Shared helpers of the plant tests.
#pragma once

#include <functional>
#include <memory>
#include <string>
#include <thread>

#include "foothold/runtime/executor.hpp"
#include "foothold/sim/scene.hpp"

namespace foothold::test {

inline std::string source(const std::string& relative) {
  return std::string(FOOTHOLD_SOURCE_DIR) + "/" + relative;
}
inline std::string hrp2_urdf() { return source("sim/robots/hrp2/hrp2.urdf"); }
inline sim::Scene flat_scene() {
  sim::Scene scene;
  scene.has_ground = true;
  return scene;
}

/// Runs `deployment` in lockstep without DDS for `ticks`, with one more component, `probe`
/// (built by `make_probe`), in its last process; `during` (optional) runs on another thread
/// while the executor runs (e.g. a swap). Returns the result and the executor's reports.
struct ProbedRun {
  runtime::RunResult result;
  std::vector<runtime::ComponentReport> reports;
};
inline ProbedRun run_with_probe(runtime::Deployment deployment, std::uint64_t ticks,
                                std::function<std::unique_ptr<Component>()> make_probe,
                                const std::function<void(runtime::Executor&)>& during = {}) {
  runtime::ComponentConfig probe;
  probe.name = "probe";
  probe.plugin = "test_probe";
  probe.process = deployment.processes.back().name;
  deployment.processes.back().components.push_back(probe);
  runtime::ExecutorOptions options;
  options.use_dds = false;
  options.verbose = false;
  options.max_ticks = ticks;
  options.builtin_plugins["test_probe"] = std::move(make_probe);
  runtime::Executor executor(deployment, options);
  executor.setup();
  std::thread side;
  if (during) side = std::thread([&] { during(executor); });
  ProbedRun run;
  run.result = executor.run();
  if (side.joinable()) side.join();
  run.reports = executor.reports();
  return run;
}

}  // namespace foothold::test
