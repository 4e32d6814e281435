// The paper's experiment end to end (lockstep, one process, real components): walking_script
// -> herdt_pattern_generator -> dynamic_task_stack (+ fcl_contact_detector) -> hqp_hcod /
// hqp_cascade -> simbody_plant, on flat ground and over seeded random obstacles. A probe
// reads walking_status and computes the CoM tracking error itself.
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <functional>
#include <sstream>
#include <thread>

#include "foothold/model/robot_description.hpp"
#include "foothold/runtime/executor.hpp"
#include "test_support.hpp"

using namespace foothold;
using namespace foothold::runtime;

namespace {

struct WalkLog {
  int samples = 0, walking_samples = 0;
  double squared_error = 0.0, max_error = 0.0;
  msg::WalkingStatus last;
  int swing_samples = 0;
  double max_com_z = -1e9;   // m, measured
};

class WalkProbe final : public Component {
 public:
  explicit WalkProbe(WalkLog& log) : log_(log) {}
  void declare(Declarations& d) override { d.input(status_, "walking_status"); }
  UpdateStatus update(const Tick&) noexcept override {
    const msg::WalkingStatus* s = status_.get();
    if (!s || !status_.fresh()) return UpdateStatus::ok;
    ++log_.samples;
    log_.last = *s;
    log_.max_com_z = std::max(log_.max_com_z, s->com_measured()[2]);
    log_.swing_samples += s->left().mode() == msg::FOOT_SWING || s->right().mode() == msg::FOOT_SWING;
    if (s->walking()) {
      const double ex = s->com_measured()[0] - s->com_reference()[0];
      const double ey = s->com_measured()[1] - s->com_reference()[1];
      const double e2 = ex * ex + ey * ey;
      ++log_.walking_samples;
      log_.squared_error += e2;
      log_.max_error = std::max(log_.max_error, std::sqrt(e2));
    }
    return UpdateStatus::ok;
  }

 private:
  WalkLog& log_;
  InputPort<msg::WalkingStatus> status_;
};

ComponentConfig* find(Deployment& deployment, const std::string& name) {
  for (auto& process : deployment.processes)
    for (auto& component : process.components)
      if (component.name == name) return &component;
  return nullptr;
}

struct WalkRun {
  WalkLog log;
  RunResult result;
  std::string solver_plugin;
  double rms() const { return std::sqrt(log.squared_error / std::max(1, log.walking_samples)); }
};

/// Runs `deployment_file` for `ticks`; `edit` changes the deployment first; `during` runs on
/// another thread while the executor runs (e.g. a swap).
WalkRun run_walk(const std::string& deployment_file, std::uint64_t ticks,
                 const std::function<void(Deployment&)>& edit = {},
                 const std::function<void(Executor&)>& during = {}) {
  Deployment deployment = load_deployment(test::source("deploy/" + deployment_file));
  if (ComponentConfig* recorder = find(deployment, "recorder")) recorder->parameters["output"] = {"", 0};
  if (edit) edit(deployment);
  WalkRun run;
  const test::ProbedRun probed = test::run_with_probe(
      deployment, ticks, [&run] { return std::make_unique<WalkProbe>(run.log); }, during);
  run.result = probed.result;
  for (const auto& report : probed.reports)
    if (report.name == "solver") run.solver_plugin = report.plugin;
  return run;
}

/// The obstacle course of another seed, for the plant and the detector alike.
std::function<void(Deployment&)> use_seed(int seed) {
  return [seed](Deployment& d) {
    find(d, "plant")->parameters["scene_seed"] = {std::to_string(seed), 0};
    find(d, "detector")->parameters["scene_seed"] = {std::to_string(seed), 0};
  };
}

/// Another terrain for the plant, the detector and the pattern generator (3D footsteps).
std::function<void(Deployment&)> use_scene(const std::string& scene) {
  return [scene](Deployment& d) {
    for (const char* name : {"plant", "detector", "pattern_generator"}) find(d, name)->parameters["scene"] = {scene, 0};
  };
}

// During a run: swaps the solver to hqp_cascade at exactly `tick` (asked half a second
// before, so the replacement is loaded and configured in time); the reply lands in `reply`.
// The swap tick is then the same in every run, and so is the swapped walk.
std::function<void(Executor&)> swap_solver_to_cascade_at(std::uint64_t tick, msg::ExecutorReply& reply) {
  return [tick, &reply](Executor& executor) {
    while (executor.current_tick() + 500 < tick) std::this_thread::sleep_for(std::chrono::milliseconds(1));
    reply = executor.swap("solver", "hqp_cascade", tick);
  };
}

}  // namespace

TEST(Walk, FlatGroundTwentySecondsWithCentimetreCoMTracking) {
  const WalkRun run = run_walk("walk_flat.xml", 20000);
  ASSERT_FALSE(run.result.failed) << run.result.failure;
  EXPECT_EQ(run.result.stopped_by, "duration") << run.result.verdict;   // no fall
  EXPECT_EQ(run.log.samples, 20000);
  EXPECT_EQ(run.log.walking_samples, 20000);
  EXPECT_LE(run.rms(), 0.01) << "CoM tracking RMS " << run.rms() << " m";
  EXPECT_GE(run.log.last.steps(), 20u);   // 0.8 s per step after the first second
  EXPECT_GT(run.log.last.right().measured().position()[0], 1.5);   // walked forward
  EXPECT_EQ(run.log.last.rejected_contacts(), 0u);
  std::printf("flat 20 s: CoM RMS %.4f m, max %.4f m, %llu steps\n", run.rms(), run.log.max_error,
              static_cast<unsigned long long>(run.log.last.steps()));
}

TEST(Walk, WithoutAPatternGeneratorTheRobotStandsTenSeconds) {
  // No walking_reference at all: the stack never walks blind, the robot stands.
  const WalkRun run = run_walk("walk_flat.xml", 10000, [](Deployment& d) {
    auto& components = d.processes.back().components;
    components.erase(std::remove_if(components.begin(), components.end(),
                                    [](const ComponentConfig& c) { return c.name == "pattern_generator"; }),
                     components.end());
  });
  ASSERT_FALSE(run.result.failed) << run.result.failure;
  EXPECT_EQ(run.result.stopped_by, "duration") << run.result.verdict;
  EXPECT_EQ(run.log.samples, 10000);
  EXPECT_EQ(run.log.walking_samples, 0);
  EXPECT_EQ(run.log.swing_samples, 0);
  EXPECT_EQ(run.log.last.steps(), 0u);
  EXPECT_GE(run.log.last.stale_references(), 9900u);
  // Still where it started: the CoM over the middle of the feet, the waist up.
  EXPECT_LT(std::abs(run.log.last.com_measured()[1]), 0.01);
  EXPECT_NEAR(run.log.last.com_measured()[2], 0.8085, 0.01);
}

TEST(Walk, SolverSwappedFromHcodToCascadeMidWalk) {
  msg::ExecutorReply reply;
  const WalkRun run = run_walk("walk_flat.xml", 10000, {}, swap_solver_to_cascade_at(5000, reply));
  ASSERT_FALSE(run.result.failed) << run.result.failure;
  ASSERT_TRUE(reply.accepted()) << reply.message();
  EXPECT_EQ(run.solver_plugin, "hqp_cascade");
  EXPECT_EQ(run.result.stopped_by, "duration") << run.result.verdict;
  EXPECT_LE(run.rms(), 0.01);
  EXPECT_GE(run.log.last.steps(), 9u);
}

// Past the paper's horizontal surfaces (deploy/walk_slope.xml, walk_stairs.xml): the pattern
// generator plans 3D footsteps on the scene (height and tilt from the terrain under each
// sole, steps moved off stair nosings), the CoM height follows the feet. Each course goes up
// to a plateau and down again; the walk must end on the far side, at the ground's height.
struct TerrainCourse {
  const char* deployment;
  const char* scene;
  double plateau;   // m above the ground
  std::uint64_t ticks;   // the deployment's duration
};

TEST(Walk, SlopesAndStairsUpAndDownWithThreeDFootsteps) {
  const TerrainCourse courses[] = {{"walk_slope.xml", "sim/scenes/slope_10.xml", 0.139, 30000},
                                   {"walk_slope.xml", "sim/scenes/slope_15.xml", 0.207, 30000},
                                   {"walk_stairs.xml", "sim/scenes/stairs_5cm.xml", 0.15, 36000},
                                   {"walk_stairs.xml", "sim/scenes/stairs_8cm.xml", 0.24, 36000}};
  for (const TerrainCourse& course : courses) {
    const WalkRun run = run_walk(course.deployment, course.ticks, use_scene(course.scene));
    ASSERT_FALSE(run.result.failed) << course.scene << ": " << run.result.failure;
    EXPECT_EQ(run.result.stopped_by, "duration") << course.scene << ": " << run.result.verdict;
    // Up on the plateau (the CoM 0.8085 m above it, within 3 cm) and down again.
    EXPECT_GT(run.log.max_com_z, 0.8085 + course.plateau - 0.03) << course.scene;
    EXPECT_NEAR(run.log.last.com_measured()[2], 0.8085, 0.02) << course.scene;
    EXPECT_GT(run.log.last.com_measured()[0], 2.7) << course.scene;   // past the far foot of the course
    EXPECT_LE(run.rms(), 0.01) << course.scene;
    std::printf("%s: CoM RMS %.4f m, highest CoM %.3f m, %llu steps, x %.2f m\n", course.scene, run.rms(),
                run.log.max_com_z, static_cast<unsigned long long>(run.log.last.steps()),
                run.log.last.com_measured()[0]);
  }
}

// Obstacles 4-40 mm high (below the 5 cm step height) in the walking corridor, seeds 1-10,
// straight or with the solver swapped from hqp_hcod to hqp_cascade half way (13 s). The issue
// asks for 9 of 10 walks without a fall in both cases, and for the runs to meet both of
// section IV-D's cases. With the plant's edge contacts a sole meets an obstacle's edge along
// a line, so most first contacts are two points: one-point landings happen in most walks,
// not all (README, walking: seeds 1 and 9 have none); every completed walk must have
// landed through the IV-D rotation at least once, and the ten walks must meet both cases.
namespace {

int walk_obstacle_seeds(bool swap_solver) {
  int completed = 0;
  unsigned long long one_point = 0, two_point = 0;
  for (int seed = 1; seed <= 10; ++seed) {
    msg::ExecutorReply reply;
    const WalkRun run = run_walk("walk_obstacles.xml", 26000, use_seed(seed),
                                 swap_solver ? swap_solver_to_cascade_at(13000, reply) : nullptr);
    EXPECT_FALSE(run.result.failed) << "seed " << seed << ": " << run.result.failure;
    if (swap_solver) {
      EXPECT_TRUE(reply.accepted()) << "seed " << seed << ": " << reply.message();
      EXPECT_EQ(reply.applied_tick(), 13000u) << "seed " << seed;
      EXPECT_EQ(run.solver_plugin, "hqp_cascade") << "seed " << seed;
    }
    const bool walked = run.result.stopped_by == "duration";
    completed += walked;
    const auto one = run.log.last.one_point_landings(), two = run.log.last.two_point_landings();
    one_point += one;
    two_point += two;
    std::printf("obstacles seed %d%s: %s, CoM RMS %.4f m, %llu steps, %llu one-point and %llu two-point landings\n",
                seed, swap_solver ? " (solver swapped at 13 s)" : "", walked ? "completed" : run.result.verdict.c_str(),
                run.rms(), static_cast<unsigned long long>(run.log.last.steps()), static_cast<unsigned long long>(one),
                static_cast<unsigned long long>(two));
    if (!walked) continue;
    EXPECT_GE(one + two, 1u) << "seed " << seed;
    EXPECT_GE(run.log.last.steps(), 25u) << "seed " << seed;
  }
  EXPECT_GE(one_point, 1u);
  EXPECT_GE(two_point, 1u);
  return completed;
}

}  // namespace

TEST(Walk, ObstacleSeedsOneToTen) {
  EXPECT_GE(walk_obstacle_seeds(false), 9) << "walks completed without a fall, of 10";
}

// The same ten seeds with the solver swapped at tick 13000 exactly (the swap is scheduled for
// that tick, so every run of this test is the same walk).
TEST(Walk, ObstacleSeedsOneToTenWithTheSolverSwappedFromHcodToCascadeMidWalk) {
  EXPECT_GE(walk_obstacle_seeds(true), 9) << "walks completed without a fall, of 10";
}

/// Why JVRC-1 cannot be walked here ("" when it can): its description
/// (sim/robots/jvrc1/robot.xml) points at the URDF in ../shared beside the checkout.
std::string jvrc1_missing() {
  try {
    model::read_robot_description(test::source("sim/robots/jvrc1/robot.xml"));
    return "";
  } catch (const std::exception& error) {
    return error.what();
  }
}

// Another robot, the same code: JVRC-1 from ../shared (skipped when absent) with a deployment
// of its own (deploy/walk_flat_jvrc1.xml: its links, sole, posture and pattern-generator set-up).
TEST(Walk, Jvrc1WalksTenStepsOnFlatGround) {
  if (const std::string why = jvrc1_missing(); !why.empty()) GTEST_SKIP() << why;
  const WalkRun run = run_walk("walk_flat_jvrc1.xml", 14000);
  ASSERT_FALSE(run.result.failed) << run.result.failure;
  EXPECT_EQ(run.result.stopped_by, "duration") << run.result.verdict;
  EXPECT_GE(run.log.last.steps(), 10u);
  EXPECT_LE(run.rms(), 0.01);
  EXPECT_GT(run.log.last.right().measured().position()[0], 0.8);
  std::printf("jvrc1 flat: CoM RMS %.4f m, %llu steps\n", run.rms(),
              static_cast<unsigned long long>(run.log.last.steps()));
}

// JVRC-1 on the obstacle course of walk_obstacles.xml (deploy/walk_obstacles_jvrc1.xml: the
// same walking set-up, JVRC-1's own numbers). Seeds 1-3 here (CI time); the 10-seed campaign
// is a benchmark (docs/experiments/walking.md).
TEST(Walk, Jvrc1WalksTheObstacleCourse) {
  if (const std::string why = jvrc1_missing(); !why.empty()) GTEST_SKIP() << why;
  for (int seed = 1; seed <= 3; ++seed) {
    const WalkRun run = run_walk("walk_obstacles_jvrc1.xml", 26000, use_seed(seed));
    ASSERT_FALSE(run.result.failed) << "seed " << seed << ": " << run.result.failure;
    EXPECT_EQ(run.result.stopped_by, "duration") << "seed " << seed << ": " << run.result.verdict;
    EXPECT_GE(run.log.last.steps(), 25u) << "seed " << seed;
    EXPECT_GE(run.log.last.one_point_landings() + run.log.last.two_point_landings() +
                  run.log.last.patch_landings(), 1u) << "seed " << seed << ": never landed on an obstacle";
    std::printf("jvrc1 obstacles seed %d: CoM RMS %.4f m, %llu steps, %llu one-point, %llu two-point, %llu patch landings\n",
                seed, run.rms(), static_cast<unsigned long long>(run.log.last.steps()),
                static_cast<unsigned long long>(run.log.last.one_point_landings()),
                static_cast<unsigned long long>(run.log.last.two_point_landings()),
                static_cast<unsigned long long>(run.log.last.patch_landings()));
  }
}
