// Tests of the Herdt et al. 2010 pattern generator core (deterministic: no clock, no random).
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdlib>
#include <functional>
#include <new>
#include <stdexcept>
#include <vector>

#include "foothold/walking/pattern_generator.hpp"

#pragma GCC diagnostic ignored "-Wmismatched-new-delete"  // malloc/free pairs on purpose

// Global allocation counter: counts operator new while `g_count_allocations` is set.
namespace {
std::atomic<bool> g_count_allocations{false};
std::atomic<long> g_allocations{0};
}  // namespace

void* operator new(std::size_t size) {
  if (g_count_allocations.load(std::memory_order_relaxed)) ++g_allocations;
  if (void* p = std::malloc(size == 0 ? 1 : size)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t size) { return operator new(size); }
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }

namespace foothold::walking {
namespace {

using Eigen::Vector2d;

Vector2d to_frame(const FootPose& frame, const Vector2d& world) {
  const double c = std::cos(frame.yaw), s = std::sin(frame.yaw);
  const Vector2d d = world - frame.position;
  return {c * d.x() + s * d.y(), -s * d.x() + c * d.y()};
}

std::vector<Vector2d> box_corners(const HerdtPatternGenerator& pg, Foot foot,
                                  const FootPose& pose) {
  const Box2d b = pg.zmp_box(foot);
  std::vector<Vector2d> corners;
  const double c = std::cos(pose.yaw), s = std::sin(pose.yaw);
  for (double x : {b.x_min, b.x_max})
    for (double y : {b.y_min, b.y_max})
      corners.push_back(pose.position + Vector2d(c * x - s * y, s * x + c * y));
  return corners;
}

// Signed distance-like test: point inside the convex hull of `points` up to `tolerance` (m).
bool inside_hull(std::vector<Vector2d> points, const Vector2d& p, double tolerance) {
  std::sort(points.begin(), points.end(), [](const Vector2d& a, const Vector2d& b) {
    return a.x() < b.x() || (a.x() == b.x() && a.y() < b.y());
  });
  auto cross = [](const Vector2d& o, const Vector2d& a, const Vector2d& b) {
    return (a.x() - o.x()) * (b.y() - o.y()) - (a.y() - o.y()) * (b.x() - o.x());
  };
  std::vector<Vector2d> hull(2 * points.size());
  std::size_t k = 0;
  for (std::size_t i = 0; i < points.size(); ++i) {  // Andrew's monotone chain
    while (k >= 2 && cross(hull[k - 2], hull[k - 1], points[i]) <= 0) --k;
    hull[k++] = points[i];
  }
  for (std::size_t i = points.size() - 1, t = k + 1; i > 0; --i) {
    while (k >= t && cross(hull[k - 2], hull[k - 1], points[i - 1]) <= 0) --k;
    hull[k++] = points[i - 1];
  }
  hull.resize(k - 1);
  for (std::size_t i = 0; i < hull.size(); ++i) {
    const Vector2d& a = hull[i];
    const Vector2d& b = hull[(i + 1) % hull.size()];
    if (cross(a, b, p) / (b - a).norm() < -tolerance) return false;
  }
  return true;
}

struct Landing {
  Foot foot;
  FootPose pose;
  double time;
  Vector2d com;
};

// Runs the generator with command(t) for `duration` s, calling `check` on every sample and
// recording the landings (single -> double support transitions).
struct WalkRun {
  std::vector<WalkingSample> samples;
  std::vector<Landing> landings;
};

WalkRun simulate(HerdtPatternGenerator& pg, const std::function<VelocityCommand(double)>& command,
             double duration) {
  WalkRun run;
  const double dt = pg.parameters().control_period;
  const int ticks = static_cast<int>(std::lround(duration / dt));
  SupportPhase previous = pg.last_sample().phase;
  for (int k = 0; k < ticks; ++k) {
    pg.set_command(command(pg.last_sample().time));
    const WalkingSample& s = pg.update();
    if (previous != SupportPhase::double_support && s.phase == SupportPhase::double_support) {
      const Foot landed = previous == SupportPhase::left_support ? Foot::right : Foot::left;
      run.landings.push_back({landed, (landed == Foot::left ? s.left_foot : s.right_foot).pose,
                              s.time, s.com_position.head<2>()});
    }
    previous = s.phase;
    run.samples.push_back(s);
  }
  return run;
}

VelocityCommand walk(double forward, double lateral = 0.0, double yaw_rate = 0.0) {
  return VelocityCommand{forward, lateral, yaw_rate, true};
}

Vector2d standing_zmp(const HerdtPatternGenerator& pg, const WalkingSample& s) {
  const Box2d l = pg.zmp_box(Foot::left), r = pg.zmp_box(Foot::right);
  auto centre = [](const Box2d& b, const FootPose& pose) {
    const Vector2d c((b.x_min + b.x_max) / 2, (b.y_min + b.y_max) / 2);
    return Vector2d(pose.position + Vector2d(std::cos(pose.yaw) * c.x() - std::sin(pose.yaw) * c.y(), std::sin(pose.yaw) * c.x() + std::cos(pose.yaw) * c.y()));
  };
  return (centre(l, s.left_foot.pose) + centre(r, s.right_foot.pose)) / 2.0;
}

TEST(pattern_generator, rejects_bad_parameters_naming_them) {
  PatternGeneratorParameters p;
  p.single_support_duration = 0.75;
  try {
    p.validate();
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("single_support_duration"), std::string::npos);
  }
  p = PatternGeneratorParameters{};
  p.zmp_margin_y = 0.06;  // the sole is 0.115 m wide: nothing left
  EXPECT_THROW(HerdtPatternGenerator{p}, std::invalid_argument);
  p = PatternGeneratorParameters{};
  p.standing_feet_distance = 0.1;
  EXPECT_THROW(HerdtPatternGenerator{p}, std::invalid_argument);
}

TEST(pattern_generator, standing_keeps_feet_still_and_zmp_centred) {
  HerdtPatternGenerator pg{PatternGeneratorParameters{}};
  pg.reset(FootPose{Vector2d(0.3, -0.2), 0.4});
  const WalkingSample first = pg.last_sample();
  const WalkRun run = simulate(pg, [](double) { return VelocityCommand{0, 0, 0, true}; }, 3.0);
  for (const WalkingSample& s : run.samples) {
    EXPECT_EQ(s.phase, SupportPhase::double_support);
    EXPECT_FALSE(s.walking);
    EXPECT_EQ(s.left_foot.pose.position, first.left_foot.pose.position);
    EXPECT_EQ(s.right_foot.pose.position, first.right_foot.pose.position);
    EXPECT_LT((s.zmp - standing_zmp(pg, s)).norm(), 1e-9);
    EXPECT_LT(s.com_velocity.norm(), 1e-9);
  }
  EXPECT_TRUE(run.landings.empty());
}

// A controller restarted where the robot stands (feet measured, not side by side at the
// standing distance, yaws a little apart): the plan starts there, stands still, then walks
// on from there in the feet's mean heading.
TEST(pattern_generator, starts_from_measured_feet_and_walks_on_from_them) {
  HerdtPatternGenerator pg{PatternGeneratorParameters{}};
  const FootPose left{Vector2d(1.52, 0.71), 0.52}, right{Vector2d(1.60, 0.52), 0.48};
  pg.reset(left, right, 7.0);
  const Vector2d com(1.57, 0.63);
  pg.set_com_state(Eigen::Vector3d(com.x(), 0, 0), Eigen::Vector3d(com.y(), 0, 0));
  const WalkRun standing = simulate(pg, [](double) { return VelocityCommand{0, 0, 0, true}; }, 1.0);
  for (const WalkingSample& s : standing.samples) {
    EXPECT_EQ(s.left_foot.pose.position, left.position);
    EXPECT_EQ(s.right_foot.pose.position, right.position);
    EXPECT_EQ(s.left_foot.pose.yaw, left.yaw);
    EXPECT_GE(s.time, 7.0);
  }
  // The CoM starts where it was measured and settles between the feet without a jump.
  EXPECT_LT((standing.samples.front().com_position.head<2>() - com).norm(), 1e-3);
  for (std::size_t k = 1; k < standing.samples.size(); ++k)
    EXPECT_LT((standing.samples[k].com_position - standing.samples[k - 1].com_position).norm(), 1e-3);
  const WalkRun run = simulate(pg, [](double) { return walk(0.2); }, 6.0);
  ASSERT_GE(run.landings.size(), 4u);
  const Landing& last = run.landings.back();
  const double heading = 0.5;   // the mean of the two yaws
  const Vector2d moved = last.pose.position - (last.foot == Foot::left ? left : right).position;
  EXPECT_GT(moved.norm(), 0.6);
  EXPECT_LT(std::abs(std::atan2(moved.y(), moved.x()) - heading), 0.15);
  EXPECT_NEAR(last.pose.yaw, heading, 1e-6);
}

TEST(pattern_generator, walks_straight_at_the_reference_velocity) {
  HerdtPatternGenerator pg{PatternGeneratorParameters{}};
  const WalkRun run = simulate(pg, [](double) { return walk(0.2); }, 10.0);
  ASSERT_GE(run.landings.size(), 8u);
  for (std::size_t k = 3; k + 1 < run.landings.size(); ++k) {
    const Landing& a = run.landings[k];
    const Landing& b = run.landings[k + 1];
    const double mean_velocity = (b.com.x() - a.com.x()) / (b.time - a.time);
    EXPECT_NEAR(mean_velocity, 0.2, 0.01) << "step " << k;
    EXPECT_NEAR(b.time - a.time, 0.8, 1e-9);
  }
  for (const WalkingSample& s : run.samples) EXPECT_EQ(s.mpc_status, MpcStatus::optimal);
}

TEST(pattern_generator, planned_landing_matches_the_actual_landing) {
  HerdtPatternGenerator pg{PatternGeneratorParameters{}};
  EXPECT_EQ(pg.previewed_steps(), 2);
  EXPECT_EQ(pg.num_variables(), 2 * 16 + 2 * 2);
  const WalkRun run = simulate(pg, [](double) { return walk(0.2, 0.0, 0.1); }, 6.0);
  int checked = 0;
  for (const Landing& landing : run.landings) {
    // The plan announced 0.3 s before the landing: time exact, pose close (the MPC refines it).
    for (const WalkingSample& s : run.samples) {
      if (std::abs(s.time - (landing.time - 0.3)) > 1e-9) continue;
      ASSERT_TRUE(s.has_swing_target);
      EXPECT_EQ(s.swing_target.foot, landing.foot);
      EXPECT_NEAR(s.swing_target.landing_time, landing.time, 1e-9);
      EXPECT_LT((s.swing_target.pose.position - landing.pose.position).norm(), 0.03);
      EXPECT_NEAR(s.swing_target.pose.yaw, landing.pose.yaw, 1e-9);
      ASSERT_GE(s.num_planned_steps, 1);
      EXPECT_NEAR(s.planned_steps[0].landing_time, landing.time, 1e-9);
      ++checked;
    }
  }
  EXPECT_GE(checked, 5);
  // In the last landing_freeze_duration the target does not move at all.
  const double freeze = pg.parameters().landing_freeze_duration;
  int frozen = 0;
  for (const Landing& landing : run.landings)
    for (const WalkingSample& s : run.samples)
      if (s.has_swing_target && s.time > landing.time - freeze + 1e-9 && s.time < landing.time) {
        EXPECT_EQ(s.swing_target.pose.position, landing.pose.position) << "t = " << s.time;
        ++frozen;
      }
  EXPECT_GT(frozen, 100);
}

TEST(pattern_generator, warm_and_cold_solves_agree) {
  HerdtPatternGenerator pg{PatternGeneratorParameters{}};
  for (int sample = 0; sample < 60; ++sample) {
    simulate(pg, [](double t) { return t < 3 ? walk(0.2) : walk(0.15, 0.03, 0.2); }, 0.1);
    ASSERT_EQ(pg.solve_current_sample(false), hqp::QpStatus::optimal);
    const Eigen::VectorXd cold = pg.qp_solution();
    ASSERT_EQ(pg.solve_current_sample(true), hqp::QpStatus::optimal);
    const Eigen::VectorXd warm = pg.qp_solution();
    EXPECT_LT((cold - warm).norm(), 1e-8 * (1.0 + cold.norm())) << "sample " << sample;
    EXPECT_LT((pg.last_solution() - warm).norm(), 1e-8 * (1.0 + cold.norm()));
  }
}

TEST(pattern_generator, turning_feet_follow_the_yaw_rate) {
  HerdtPatternGenerator pg{PatternGeneratorParameters{}};
  const WalkRun run = simulate(pg, [](double) { return walk(0.2, 0.0, 0.2); }, 8.0);
  ASSERT_GE(run.landings.size(), 8u);
  for (std::size_t k = 1; k < run.landings.size(); ++k)
    EXPECT_GT(run.landings[k].pose.yaw, run.landings[k - 1].pose.yaw);
  // Over the last steps the feet turn at the commanded rate.
  const Landing& a = run.landings[run.landings.size() - 5];
  const Landing& b = run.landings.back();
  EXPECT_NEAR((b.pose.yaw - a.pose.yaw) / (b.time - a.time), 0.2, 0.02);
  // ... and the walking direction follows the feet.
  const WalkingSample& last = run.samples.back();
  const double heading = std::atan2(last.com_velocity.y(), last.com_velocity.x());
  EXPECT_LT(std::abs(std::remainder(heading - b.pose.yaw, 2 * M_PI)), 0.6);
}

void expect_zmp_in_support(const HerdtPatternGenerator& pg, const WalkRun& run) {
  const PatternGeneratorParameters& p = pg.parameters();
  int checked = 0;
  for (const WalkingSample& s : run.samples) {
    ASSERT_TRUE(std::isfinite(s.zmp.x()) && std::isfinite(s.zmp.y()));
    if (!s.sample_boundary) continue;
    std::vector<Vector2d> corners;
    for (const auto* foot : {&s.left_foot, &s.right_foot}) {
      if (!foot->in_contact) continue;
      const Foot which = foot == &s.left_foot ? Foot::left : Foot::right;
      const auto c = box_corners(pg, which, foot->pose);
      corners.insert(corners.end(), c.begin(), c.end());
    }
    ASSERT_FALSE(corners.empty());
    EXPECT_TRUE(inside_hull(corners, s.zmp, 1e-7))
        << "t = " << s.time << " zmp " << s.zmp.transpose();
    ++checked;
  }
  EXPECT_GT(checked, 10);
  (void)p;
}

TEST(pattern_generator, zmp_inside_the_support_polygon_with_margin) {
  HerdtPatternGenerator pg{PatternGeneratorParameters{}};
  const WalkRun run = simulate(
      pg,
      [](double t) {
        if (t < 6) return walk(0.2);
        if (t < 12) return walk(0.2, 0.0, 0.2);
        if (t < 16) return walk(0.05, 0.08, -0.1);
        return VelocityCommand{0, 0, 0, false};
      },
      20.0);
  expect_zmp_in_support(pg, run);
}

void expect_reachable_alternating(const HerdtPatternGenerator& pg, const WalkRun& run,
                                  const FootPose& first_support_right,
                                  const FootPose& first_support_left) {
  const PatternGeneratorParameters& p = pg.parameters();
  const double tol = 1e-6;
  ASSERT_FALSE(run.landings.empty());
  for (std::size_t k = 0; k < run.landings.size(); ++k) {
    const Landing& step = run.landings[k];
    FootPose previous;
    if (k == 0)
      previous = step.foot == Foot::left ? first_support_right : first_support_left;
    else
      previous = run.landings[k - 1].pose;
    if (k > 0) {
      EXPECT_NE(step.foot, run.landings[k - 1].foot) << "step " << k;
    }
    const Vector2d d = to_frame(previous, step.pose.position);
    const double side = step.foot == Foot::left ? 1.0 : -1.0;
    EXPECT_GE(d.x(), p.reachability.x_min - tol) << "step " << k;
    EXPECT_LE(d.x(), p.reachability.x_max + tol) << "step " << k;
    EXPECT_GE(side * d.y(), p.reachability.y_min - tol) << "step " << k;
    EXPECT_LE(side * d.y(), p.reachability.y_max + tol) << "step " << k;
    EXPECT_LE(std::abs(std::remainder(step.pose.yaw - previous.yaw, 2 * M_PI)),
              p.max_step_yaw + 1e-12);
  }
}

TEST(pattern_generator, footsteps_alternate_and_are_reachable) {
  HerdtPatternGenerator pg{PatternGeneratorParameters{}};
  const WalkingSample start = pg.last_sample();
  const WalkRun run = simulate(
      pg, [](double t) { return t < 7 ? walk(0.3, 0.0, 0.1) : walk(0.1, -0.1, -0.3); }, 14.0);
  ASSERT_GE(run.landings.size(), 12u);
  expect_reachable_alternating(pg, run, start.right_foot.pose, start.left_foot.pose);
}

TEST(pattern_generator, com_and_zmp_satisfy_the_cart_table_model) {
  HerdtPatternGenerator pg{PatternGeneratorParameters{}};
  const WalkRun run = simulate(pg, [](double) { return walk(0.2, 0.0, 0.1); }, 6.0);
  const PatternGeneratorParameters& p = pg.parameters();
  const double h_g = p.com_height / p.gravity, dt = p.control_period;
  for (std::size_t k = 0; k < run.samples.size(); ++k) {
    const WalkingSample& s = run.samples[k];
    for (int axis = 0; axis < 2; ++axis)
      EXPECT_NEAR(s.zmp(axis), s.com_position(axis) - h_g * s.com_acceleration(axis), 1e-9);
    EXPECT_NEAR(s.com_position.z(), p.ground_height + p.com_height, 1e-12);
    if (k == 0) continue;
    // Continuity of the integrated state: x' and x'' consistent with the tick before.
    const WalkingSample& r = run.samples[k - 1];
    for (int axis = 0; axis < 2; ++axis) {
      const double predicted = r.com_position(axis) + dt * r.com_velocity(axis) +
                               dt * dt / 2 * r.com_acceleration(axis);
      EXPECT_NEAR(s.com_position(axis), predicted, 1e-5);
      EXPECT_NEAR(s.com_velocity(axis), r.com_velocity(axis) + dt * r.com_acceleration(axis),
                  2e-3);
    }
  }
}

TEST(pattern_generator, stopping_returns_to_double_support_between_the_feet) {
  HerdtPatternGenerator pg{PatternGeneratorParameters{}};
  const WalkRun run = simulate(
      pg, [](double t) { return t < 5.3 ? walk(0.2, 0.0, 0.15) : walk(0.0); }, 10.0);
  const WalkingSample& s = run.samples.back();
  EXPECT_FALSE(s.walking);
  EXPECT_EQ(s.phase, SupportPhase::double_support);
  EXPECT_LT(s.com_velocity.norm(), 1e-3);
  EXPECT_LT((s.com_position.head<2>() - standing_zmp(pg, s)).norm(), 2e-3);
  EXPECT_NEAR(s.left_foot.pose.yaw, s.right_foot.pose.yaw, 1e-12);
  const Vector2d d = to_frame(s.right_foot.pose, s.left_foot.pose.position);
  EXPECT_NEAR(d.x(), 0.0, 1e-9);
  EXPECT_NEAR(d.y(), pg.parameters().standing_feet_distance, 1e-9);
  expect_zmp_in_support(pg, run);
  // It walks again from there.
  const WalkRun again = simulate(pg, [](double) { return walk(0.2); }, 3.0);
  EXPECT_GE(again.landings.size(), 2u);
}

TEST(pattern_generator, stopping_at_any_moment_of_the_step) {
  for (double stop = 4.0; stop < 5.7; stop += 0.15) {
    HerdtPatternGenerator pg{PatternGeneratorParameters{}};
    const WalkRun run = simulate(
        pg, [stop](double t) { return t < stop ? walk(0.25, 0.03, -0.1) : walk(0.0); }, 10.0);
    const WalkingSample& s = run.samples.back();
    EXPECT_FALSE(s.walking) << "stop at " << stop;
    EXPECT_LT(s.com_velocity.norm(), 1e-3) << "stop at " << stop;
    EXPECT_LT((s.com_position.head<2>() - standing_zmp(pg, s)).norm(), 2e-3) << "stop at " << stop;
    expect_zmp_in_support(pg, run);
  }
}

TEST(pattern_generator, lateral_command_side_steps_without_crossing) {
  HerdtPatternGenerator pg{PatternGeneratorParameters{}};
  const WalkingSample start = pg.last_sample();
  const WalkRun run = simulate(pg, [](double) { return walk(0.0, 0.05); }, 10.0);
  ASSERT_GE(run.landings.size(), 8u);
  expect_reachable_alternating(pg, run, start.right_foot.pose, start.left_foot.pose);
  const Landing& a = run.landings[3];
  const Landing& b = run.landings.back();
  EXPECT_NEAR((b.com.y() - a.com.y()) / (b.time - a.time), 0.05, 0.005);
  EXPECT_NEAR(b.com.x() - a.com.x(), 0.0, 0.02);
  for (const WalkingSample& s : run.samples) {
    const Vector2d d = to_frame(s.right_foot.pose, s.left_foot.pose.position);
    EXPECT_GT(d.y(), pg.parameters().reachability.y_min - 1e-6) << "t = " << s.time;
  }
}

TEST(pattern_generator, bad_commands_are_clamped_or_ignored) {
  HerdtPatternGenerator pg{PatternGeneratorParameters{}};
  const PatternGeneratorParameters& p = pg.parameters();
  EXPECT_EQ(pg.set_command(walk(0.1, 0.0, 0.1)), CommandResult::accepted);
  EXPECT_FALSE(pg.clamp_episode_started());
  EXPECT_EQ(pg.set_command(walk(5.0, -1.0, 3.0)), CommandResult::clamped);
  EXPECT_TRUE(pg.clamp_episode_started());  // report it ...
  EXPECT_EQ(pg.set_command(walk(5.0, -1.0, 3.0)), CommandResult::clamped);
  EXPECT_FALSE(pg.clamp_episode_started());  // ... once
  EXPECT_EQ(pg.set_command(walk(0.1)), CommandResult::accepted);
  EXPECT_EQ(pg.set_command(walk(0.0, 0.0, -9.0)), CommandResult::clamped);
  EXPECT_TRUE(pg.clamp_episode_started());  // a new episode
  EXPECT_DOUBLE_EQ(pg.command().yaw_rate, -p.max_yaw_rate);
  EXPECT_EQ(pg.set_command(walk(5.0, -1.0, 3.0)), CommandResult::clamped);
  EXPECT_DOUBLE_EQ(pg.command().forward, p.max_forward_velocity);
  EXPECT_DOUBLE_EQ(pg.command().lateral, -p.max_lateral_velocity);
  EXPECT_DOUBLE_EQ(pg.command().yaw_rate, p.max_yaw_rate);
  EXPECT_EQ(pg.set_command(walk(std::nan(""), 0.0, 0.0)), CommandResult::rejected_non_finite);
  EXPECT_EQ(pg.set_command(walk(0.1, INFINITY, 0.0)), CommandResult::rejected_non_finite);
  EXPECT_EQ(pg.non_finite_commands(), 2u);
  EXPECT_DOUBLE_EQ(pg.command().forward, p.max_forward_velocity);  // last valid holds
}

TEST(pattern_generator, infeasible_state_degrades_without_a_jump) {
  PatternGeneratorParameters p;
  p.capture_point_constraint = true;  // makes an uncatchable CoM state infeasible
  HerdtPatternGenerator pg{p};
  simulate(pg, [](double) { return walk(0.2); }, 3.05);
  for (const WalkingSample& s : simulate(pg, [](double) { return walk(0.2); }, 2.0).samples)
    ASSERT_EQ(s.mpc_status, MpcStatus::optimal) << "t = " << s.time;
  // A sideways CoM kick that no ZMP inside the feet can catch within the horizon.
  const WalkingSample before = pg.last_sample();
  pg.set_com_state(Eigen::Vector3d(before.com_position.x(), before.com_velocity.x(), 0.0),
                   Eigen::Vector3d(before.com_position.y(), 1.5, 0.0));
  const WalkRun run = simulate(pg, [](double) { return walk(0.2); }, 0.5);
  EXPECT_GT(pg.failed_solves(), 0u);
  bool saw_fallback = false;
  const double dt = p.control_period;
  for (std::size_t k = 0; k < run.samples.size(); ++k) {
    const WalkingSample& s = run.samples[k];
    saw_fallback |= s.mpc_status != MpcStatus::optimal;
    ASSERT_TRUE(s.com_position.allFinite() && s.com_velocity.allFinite() &&
                s.com_acceleration.allFinite() && s.zmp.allFinite());
    const WalkingSample& r = k == 0 ? before : run.samples[k - 1];
    // Continuous: the position moves by about v dt, the velocity by about a dt.
    EXPECT_LT((s.com_position - r.com_position).norm(), 2.0 * dt * (1.0 + r.com_velocity.norm()))
        << "jump at t = " << s.time;
    if (k > 0) {  // (the kick itself is the one velocity jump)
      EXPECT_LT((s.com_velocity - r.com_velocity).norm(),
                2.0 * dt * (1.0 + r.com_acceleration.norm()))
          << "jump at t = " << s.time;
    }
  }
  EXPECT_TRUE(saw_fallback);
}

PatternGeneratorParameters with_footstep_search() {
  PatternGeneratorParameters p;
  p.footstep_search_radius = 0.1;   // the plugin's default
  return p;
}

/// Straight ahead at 0.1 m/s for `duration` s on `ground`, from standing at the origin.
WalkRun walk_on(HerdtPatternGenerator& pg, const GroundModel& ground, double duration) {
  pg.set_ground_model(&ground);
  pg.reset(FootPose{Vector2d(0.0, -0.095), 0.0});
  return simulate(pg, [](double) { return walk(0.1); }, duration);
}

// A ground model for the 3D footstep tests: stairs of 5 cm rises whose nosings are at x = 0.5,
// 0.8 and 1.1 m (30 cm treads), a sole (x -0.08..0.11 about its frame) over a nosing does not
// rest flat; beyond 1.4 m a ramp of slope 0.1 (a tilted step).
class StairsThenRamp final : public GroundModel {
 public:
  static constexpr double kNosings[3] = {0.5, 0.8, 1.1};
  static double height(double x) {
    double z = 0.0;
    for (double nosing : kNosings) z += x >= nosing ? 0.05 : 0.0;
    return x > 1.4 ? z + 0.1 * (x - 1.4) : z;
  }
  static bool over_a_nosing(double x) {
    for (double nosing : kNosings)
      if (x - 0.08 <= nosing && x + 0.11 >= nosing) return true;
    return false;
  }
  bool place(FootPose& sole, Foot) const override {
    const double x = sole.position.x();
    sole.z = height(x);
    sole.normal = x > 1.4 ? Eigen::Vector3d(-0.1, 0.0, 1.0).normalized() : Eigen::Vector3d::UnitZ();
    return !over_a_nosing(x);
  }
};

TEST(pattern_generator, update_does_not_allocate) {
  HerdtPatternGenerator pg{with_footstep_search()};
  const StairsThenRamp ground;   // the footstep search and the 3D placement included
  pg.set_ground_model(&ground);
  simulate(pg, [](double) { return walk(0.2); }, 0.5);  // warm-up outside the count
  const double dt = pg.parameters().control_period;
  g_allocations = 0;
  g_count_allocations = true;
  long ticks = 0;
  for (double t = 0; t < 12.0; t += dt, ++ticks) {
    VelocityCommand c = t < 4 ? walk(0.2) : t < 8 ? walk(0.2, 0.05, 0.2) : walk(0.0);
    pg.set_command(c);
    pg.update();
  }
  g_count_allocations = false;
  EXPECT_EQ(g_allocations.load(), 0) << "over " << ticks << " ticks";
  EXPECT_FALSE(pg.last_sample().walking);
}

TEST(pattern_generator, plans_footsteps_in_3d_on_a_ground_model) {
  const PatternGeneratorParameters p = with_footstep_search();
  HerdtPatternGenerator pg{p};
  const StairsThenRamp ground;
  const WalkRun run = walk_on(pg, ground, 22.0);
  ASSERT_GE(run.landings.size(), 20u);
  for (const Landing& landing : run.landings) {
    // Every landing on the terrain's height and tilt, none over a nosing.
    const FootPose& pose = landing.pose;
    EXPECT_DOUBLE_EQ(pose.z, StairsThenRamp::height(pose.position.x())) << "t = " << landing.time;
    EXPECT_FALSE(StairsThenRamp::over_a_nosing(pose.position.x()))
        << "landed over a nosing at x = " << pose.position.x() << ", t = " << landing.time;
    if (pose.position.x() > 1.4) {
      EXPECT_LT(pose.normal.x(), -0.09);
    }
  }
  EXPECT_GT(run.landings.back().pose.position.x(), 1.5) << "up the stairs and onto the ramp";
  EXPECT_GE(pg.moved_steps(), 1u);
  EXPECT_EQ(pg.unplaceable_steps(), 0u);
  // The CoM height follows the feet: com_height above the mean of the soles' heights in
  // double support, with a continuous vertical velocity.
  double previous_velocity = 0.0, largest_jump = 0.0;
  for (const WalkingSample& s : run.samples) {
    if (s.phase == SupportPhase::double_support) {
      EXPECT_NEAR(s.com_position.z(), p.com_height + 0.5 * (s.left_foot.pose.z + s.right_foot.pose.z), 1e-9)
          << "t = " << s.time;
    }
    largest_jump = std::max(largest_jump, std::abs(s.com_velocity.z() - previous_velocity));
    previous_velocity = s.com_velocity.z();
  }
  EXPECT_GT(run.samples.back().com_position.z(), p.com_height + 0.15);
  EXPECT_LT(largest_jump, 0.01) << "m/s between two ticks";
}

// An edge at x = 0.6 m under flat ground: no sole may rest over it, so one stride is 19 cm or
// more; the walk must go on past it (a step moved far puts the ZMP far ahead of the CoM: a
// plan that does not stay catchable then pushes the CoM back, and the robot walks backwards).
class EdgeBand final : public GroundModel {
 public:
  static bool over(double x) { return x + 0.11 >= 0.6 && x - 0.08 <= 0.6; }
  bool place(FootPose& sole, Foot) const override {
    sole.z = 0.0;
    sole.normal = Eigen::Vector3d::UnitZ();
    return !over(sole.position.x());
  }
};

TEST(pattern_generator, a_step_moved_far_keeps_the_plan_catchable) {
  const PatternGeneratorParameters p = with_footstep_search();
  HerdtPatternGenerator pg{p};
  const EdgeBand ground;
  const WalkRun run = walk_on(pg, ground, 14.0);
  ASSERT_GE(run.landings.size(), 12u);
  // The search is best effort: a step with no catchable flat place lands where the MPC put
  // it, and is counted (the plugin warns). Here once at most.
  int over = 0;
  for (const Landing& landing : run.landings) over += EdgeBand::over(landing.pose.position.x());
  EXPECT_LE(over, 1);
  if (over > 0) {
    EXPECT_GE(pg.unplaceable_steps(), 1u);
  }
  // Never walking backwards: no landing 10 cm behind the previous one (without the capture
  // check the feet run back at the reachability's limit, 20 cm a step).
  for (std::size_t k = 1; k < run.landings.size(); ++k)
    EXPECT_GT(run.landings[k].pose.position.x(), run.landings[k - 1].pose.position.x() - 0.1)
        << "walked backwards at t = " << run.landings[k].time;
  EXPECT_GT(run.landings.back().pose.position.x(), 1.0);
  EXPECT_GE(pg.moved_steps(), 1u);
}

TEST(pattern_generator, without_a_ground_model_footsteps_are_on_the_ground_plane) {
  PatternGeneratorParameters p;
  p.ground_height = 0.02;
  HerdtPatternGenerator pg{p};
  const WalkRun run = simulate(pg, [](double) { return walk(0.2); }, 4.0);
  for (const Landing& landing : run.landings) {
    EXPECT_EQ(landing.pose.z, 0.02);
    EXPECT_EQ(landing.pose.normal, Eigen::Vector3d::UnitZ());
  }
  for (const WalkingSample& s : run.samples) {
    EXPECT_EQ(s.com_position.z(), 0.02 + p.com_height);
    EXPECT_EQ(s.com_velocity.z(), 0.0);
  }
}

}  // namespace
}  // namespace foothold::walking
