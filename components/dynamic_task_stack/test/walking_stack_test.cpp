// The walking stack core on the HRP-2-class model (no plant, no DDS): foot modes driven by the
// pattern generator's phase and by detected contacts, the levels it builds, bad contact
// points, and its output maps solved by the cascade HQP against the model's forward dynamics.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <map>
#include <random>
#include <sstream>

#include "foothold/hqp/cascade.hpp"
#include "foothold/hqp/hcod.hpp"
#include "foothold/hqp/solution.hpp"
#include "foothold/model/robot_model.hpp"
#include "foothold/stack/walking_stack.hpp"
#include "standing.hpp"

using namespace foothold;
using namespace foothold::stack;

namespace {

using test::kRobot;
using test::Standing;

const hqp::HqpLevel* level(const hqp::HqpProblem& p, const std::string& name) {
  for (const auto& l : p.levels)
    if (l.name == name) return &l;
  return nullptr;
}

// A generator sample: single support on the left foot (the right one swings to 0.15 m ahead).
WalkingTarget right_swing(const WalkingStack& stack, double landing_time) {
  WalkingTarget t;
  t.com = stack.com();
  t.swing_foot = 0;
  for (int f = 0; f < 2; ++f) {
    t.foot_reference[static_cast<std::size_t>(f)].translation() = stack.foot_placement(f).translation - Eigen::Vector3d(0, 0, 0.105);
  }
  t.has_landing[0] = true;
  t.landing[0].translation() = t.foot_reference[0].translation() + Eigen::Vector3d(0.15, 0, 0);
  t.landing_time[0] = landing_time;
  return t;
}

// What the detector reports: `right` plus the four corners of the standing left foot.
std::vector<ObservedContact> touching(const WalkingStack& stack, std::vector<ObservedContact> right) {
  for (int i = 0; i < 4; ++i) right.push_back({1, stack.sole_corner(1, i)});
  return right;
}

// Standing, then the generator starts a right swing landing at 0.7 s (updates at 0 and 1 ms).
struct SwingingRight {
  Standing s;
  WalkingStack stack;
  WalkingTarget target;
  std::vector<ObservedContact> contacts;
  explicit SwingingRight(const WalkingStackParameters& parameters = test::hrp2_parameters())
      : stack(s.model, parameters) {
    stack.update(0.0, s.q, s.v, nullptr, nullptr);
    target = right_swing(stack, 0.7);
    stack.update(0.001, s.q, s.v, &target, nullptr);
  }
  /// One tick at `time` with the detector reporting `right` (plus the standing left foot).
  void touch(double time, std::vector<ObservedContact> right) {
    contacts = touching(stack, std::move(right));
    stack.update(time, s.q, s.v, &target, &contacts);
  }
};

}  // namespace

TEST(WalkingStack, StandsOnEightCornersWithoutAReference) {
  Standing s;
  WalkingStack stack(s.model, test::hrp2_parameters());
  stack.update(0.0, s.q, s.v, nullptr, nullptr);
  EXPECT_EQ(stack.foot(0).mode, FootMode::support);
  EXPECT_EQ(stack.foot(1).mode, FootMode::support);
  EXPECT_EQ(stack.contact_points(), 8);
  const hqp::HqpProblem& p = stack.problem();
  EXPECT_EQ(p.num_variables, stack.dynamics().motion_dimension() + 24);
  ASSERT_NE(level(p, "dynamics"), nullptr);
  EXPECT_EQ(level(p, "dynamics")->num_rows(), 6);
  EXPECT_EQ(level(p, "com")->num_rows(), 2);
  EXPECT_EQ(level(p, "waist")->num_rows(), 3);
  EXPECT_EQ(level(p, "posture")->num_rows(), s.model.nj());
  EXPECT_EQ(level(p, "swing_foot"), nullptr);
  EXPECT_EQ(level(p, "foot_extremes"), nullptr);
  EXPECT_TRUE(hqp::validate(p).empty()) << hqp::validate(p);
}

TEST(WalkingStack, SwingsWhenTheGeneratorSaysSoAndLandsOnDetectedContacts) {
  Standing s;
  WalkingStack stack(s.model, test::hrp2_parameters());
  stack.update(0.0, s.q, s.v, nullptr, nullptr);
  WalkingTarget target = right_swing(stack, 0.7);
  std::vector<ObservedContact> contacts;
  stack.update(0.001, s.q, s.v, &target, nullptr);
  ASSERT_EQ(stack.foot(0).mode, FootMode::swing);
  EXPECT_EQ(stack.foot(0).points.size(), 0u);
  EXPECT_EQ(stack.contact_points(), 4);
  ASSERT_NE(level(stack.problem(), "swing_foot"), nullptr);
  EXPECT_EQ(level(stack.problem(), "swing_foot")->num_rows(), 6);
  // Contacts during the first (rising) phase are ignored.
  const Eigen::Vector3d heel_outer = stack.sole_corner(0, 2);
  stack.update(0.1, s.q, s.v, &target, &(contacts = touching(stack, {{0, heel_outer}})));
  EXPECT_EQ(stack.foot(0).mode, FootMode::swing);
  // Coming down: one point touches -> landing, eq. 25 selects two extremes to bring down.
  stack.update(0.5, s.q, s.v, &target, &(contacts = touching(stack, {{0, heel_outer}})));
  ASSERT_EQ(stack.foot(0).mode, FootMode::landing);
  EXPECT_EQ(stack.foot(0).first_case, ContactCase::one_point);
  EXPECT_EQ(stack.foot(0).selection.count(), 2);
  EXPECT_EQ(stack.counters().one_point_landings, 1u);
  EXPECT_EQ(stack.foot(0).solver_points(), 1);
  EXPECT_EQ(stack.contact_points(), 5);
  EXPECT_EQ(level(stack.problem(), "swing_foot"), nullptr);
  ASSERT_NE(level(stack.problem(), "foot_extremes"), nullptr);
  EXPECT_EQ(level(stack.problem(), "foot_extremes")->num_rows(), 2);
  // A second contact removes the closest selected extreme's task.
  const Eigen::Vector3d heel_inner = stack.sole_corner(0, 1);
  stack.update(0.51, s.q, s.v, &target, &(contacts = touching(stack, {{0, heel_outer}, {0, heel_inner}})));
  EXPECT_EQ(stack.foot(0).mode, FootMode::landing);
  EXPECT_EQ(stack.foot(0).selection.count(), 1);
  EXPECT_FALSE(stack.foot(0).selection.bring_down[1]);
  // A third, off the line, but the triangle heel-heel-front left misses the point below the
  // ankle (by 3 mm): a patch, the foot tips over its diagonal on the two points at its ends,
  // the front-right corner (3) goes down.
  const Eigen::Vector3d front_left = stack.sole_corner(0, 0), front_right = stack.sole_corner(0, 3);
  stack.update(0.52, s.q, s.v, &target, &(contacts = touching(stack, {{0, heel_outer}, {0, heel_inner}, {0, front_left}})));
  EXPECT_EQ(stack.foot(0).mode, FootMode::landing);
  EXPECT_EQ(stack.foot(0).selection.contact_case, ContactCase::patch);
  EXPECT_EQ(stack.foot(0).selection.count(), 1);
  EXPECT_TRUE(stack.foot(0).selection.bring_down[3]);
  EXPECT_EQ(stack.foot(0).solver_points(), 2);
  EXPECT_EQ(stack.dynamics().contact_dimension(), 3 * 6);
  // The fourth: support, the step ends, every point in the solver.
  stack.update(0.525, s.q, s.v, &target,
               &(contacts = touching(stack, {{0, heel_outer}, {0, heel_inner}, {0, front_left}, {0, front_right}})));
  EXPECT_EQ(stack.foot(0).mode, FootMode::support);
  EXPECT_EQ(stack.foot(0).solver_points(), 4);
  EXPECT_EQ(stack.counters().steps, 1u);
  EXPECT_EQ(level(stack.problem(), "foot_extremes"), nullptr);
  // The generator still says "right swings" for this step: the landed foot is not lifted again.
  stack.update(0.53, s.q, s.v, &target, &(contacts = touching(stack, {})));
  EXPECT_EQ(stack.foot(0).mode, FootMode::support);
}

TEST(WalkingStack, NewContactsAreRampedIn) {
  WalkingStackParameters parameters = test::hrp2_parameters();
  parameters.force_ramp_time = 0.1;
  SwingingRight w(parameters);
  WalkingStack& stack = w.stack;
  w.touch(0.5, {{0, stack.sole_corner(0, 2)}});
  w.touch(0.55, {{0, stack.sole_corner(0, 2)}});
  // The right foot's point is the first body's only point: its normal force row is the first
  // row of the contact level, capped at half the weight 0.05 s into a 0.1 s ramp.
  const hqp::HqpLevel* contact = level(stack.problem(), "contact_and_limits");
  ASSERT_NE(contact, nullptr);
  const double weight = w.s.model.total_mass() * 9.81;
  EXPECT_NEAR(contact->upper[0], 0.5 * weight, 1e-9 * weight);
  EXPECT_EQ(contact->lower[0], 0.0);
}

TEST(WalkingStack, TheExtremesComeDownAtTheCappedVelocity) {
  // The foot-extreme tasks are PD towards `extreme_depth` below the landing height with their
  // velocity capped at `descent_velocity`: reference = -kv (zdot - clamp(-(kp/kv) e, +-cap)).
  // The robot is at rest (v = 0: no drift, delta_c = 0), so each row's bound is that reference.
  // The right sole is on the ground (z = 0) at the generator's landing height: e = 0.05 m.
  for (const double cap : {0.1, 1.0}) {
    WalkingStackParameters parameters = test::hrp2_parameters();
    parameters.descent_velocity = cap;
    SwingingRight w(parameters);
    w.touch(0.5, {{0, w.stack.sole_corner(0, 2)}});   // the heel's inner corner: eq. 25
    ASSERT_EQ(w.stack.foot(0).mode, FootMode::landing);
    const hqp::HqpLevel* extremes = level(w.stack.problem(), "foot_extremes");
    ASSERT_NE(extremes, nullptr);
    ASSERT_EQ(extremes->num_rows(), 2);
    const double kp = parameters.kp_extreme, kv = 2.0 * std::sqrt(kp);
    const double velocity_target = std::max(-(kp / kv) * parameters.extreme_depth, -cap);   // -0.1 or -0.25
    for (int i = 0; i < 2; ++i) {
      EXPECT_NEAR(extremes->lower[i], -kv * (0.0 - velocity_target), 1e-12) << "cap " << cap << ", row " << i;
      EXPECT_EQ(extremes->lower[i], extremes->upper[i]);
    }
  }
}

TEST(WalkingStack, APointEnteringTheSolverLateIsRampedFromThen) {
  // A landing foot holds only the points it rotates about; when it becomes a support the
  // others enter the solver, and their force ramp starts then, not when they were first seen.
  WalkingStackParameters parameters = test::hrp2_parameters();
  parameters.force_ramp_time = 0.1;
  SwingingRight w(parameters);
  WalkingStack& stack = w.stack;
  // Three points close together at the front-right corner (a box corner under the toe): 6 cm^2,
  // not a support; the foot rotates about the farthest two.
  const std::vector<ObservedContact> toe = {{0, {0.11, -0.045, -0.105}}, {0, {0.09, -0.045, -0.105}},
                                            {0, {0.11, -0.015, -0.105}}};
  w.touch(0.5, toe);
  ASSERT_EQ(stack.foot(0).mode, FootMode::landing);
  EXPECT_EQ(stack.foot(0).solver_points(), 2);
  // 0.2 s later the heel comes down: support, with the third toe point (seen at 0.5 s) ramped
  // from 0.7 s. Bodies are in foot order, points in the foot's order: the right foot's rows
  // come first in the contact level (normal force row, then its four pyramid faces).
  std::vector<ObservedContact> down = toe;
  down.push_back({0, stack.sole_corner(0, 1)});
  down.push_back({0, stack.sole_corner(0, 2)});
  w.touch(0.7, down);
  w.touch(0.75, down);
  ASSERT_EQ(stack.foot(0).mode, FootMode::support);
  ASSERT_EQ(stack.foot(0).solver_points(), 4);
  ASSERT_EQ(stack.foot(0).in_solver.size(), stack.foot(0).points.size());
  ASSERT_EQ(stack.foot(0).point_since.size(), stack.foot(0).points.size());
  const hqp::HqpLevel* contact = level(stack.problem(), "contact_and_limits");
  ASSERT_NE(contact, nullptr);
  const double weight = w.s.model.total_mass() * 9.81;
  int half_ramped = 0, full = 0;
  for (int k = 0; k < 4; ++k) {
    const double cap = contact->upper[5 * k];
    ASSERT_EQ(contact->A.row(5 * k).tail(stack.dynamics().contact_dimension()).sum(), 1.0);   // a normal row
    half_ramped += std::abs(cap - 0.5 * weight) < 1e-9 * weight;
    full += std::isinf(cap);
  }
  // keep_widest_points keeps four of the five: the heel corners and the toe's outer two. Of
  // those, only the pivot (0.11, -0.015) was in the solver from 0.5 s (ramp done); the corner
  // (0.11, -0.045), seen at 0.5 s but not a pivot, and the heel corners entered at 0.7 s.
  EXPECT_EQ(full, 1);
  EXPECT_EQ(half_ramped, 3);
}

TEST(WalkingStack, TheFourPointsKeptMakeASupportWhenSomeFourDo) {
  // Five points holding the point below the ankle 1 cm deep; the four spanning the largest
  // area (the rectangle y in [0.005, 0.06]) miss it. The stack keeps four that hold it: a
  // support, not a patch.
  SwingingRight w;
  WalkingStack& stack = w.stack;
  const std::vector<ObservedContact> five = {{0, {0.1, 0.06, -0.105}}, {0, {-0.07, 0.06, -0.105}},
                                             {0, {0.1, 0.005, -0.105}}, {0, {-0.07, 0.005, -0.105}},
                                             {0, {0.0, -0.01, -0.105}}};
  w.touch(0.5, five);
  EXPECT_EQ(stack.foot(0).mode, FootMode::support);
  ASSERT_EQ(stack.foot(0).points.size(), 4u);
  bool kept_the_low_point = false;
  for (const auto& p : stack.foot(0).points) kept_the_low_point = kept_the_low_point || p.y() < 0.0;
  EXPECT_TRUE(kept_the_low_point);
}

TEST(WalkingStack, AFirstContactOnAPatchOffTheCentreIsCountedAndTipsOverIt) {
  // The front of the sole lands on a box whose edge crosses it at x = 0.03 (92 cm^2, the
  // point below the ankle 3 cm behind the patch): a patch landing, on its back edge's points.
  SwingingRight w;
  const std::vector<ObservedContact> front = {{0, {0.11, -0.045, -0.105}}, {0, {0.11, 0.07, -0.105}},
                                              {0, {0.03, 0.07, -0.105}}, {0, {0.03, -0.045, -0.105}}};
  w.touch(0.5, front);
  EXPECT_EQ(w.stack.foot(0).mode, FootMode::landing);
  EXPECT_EQ(w.stack.foot(0).first_case, ContactCase::patch);
  EXPECT_EQ(w.stack.counters().patch_landings, 1u);
  EXPECT_EQ(w.stack.counters().one_point_landings + w.stack.counters().two_point_landings, 0u);
  ASSERT_EQ(w.stack.foot(0).solver_points(), 2);
  for (std::size_t i = 0; i < 4; ++i)
    EXPECT_EQ(w.stack.foot(0).in_solver[i] != 0, w.stack.foot(0).points[i].x() < 0.05) << i;
  // The heel pair goes down (right sole: corners 1 and 2 are the heel's).
  EXPECT_EQ(w.stack.foot(0).selection.count(), 2);
  EXPECT_TRUE(w.stack.foot(0).selection.bring_down[1]);
  EXPECT_TRUE(w.stack.foot(0).selection.bring_down[2]);
}

TEST(WalkingStack, RejectsNonFiniteAndOffSoleContactsWithACount) {
  SwingingRight w;
  WalkingStack& stack = w.stack;
  const double nan = std::nan("");
  w.touch(0.5, {{0, Eigen::Vector3d(nan, 0.0, -0.105)},   // NaN
                {0, Eigen::Vector3d(0.3, 0.0, -0.105)},   // ahead of the toe
                {0, Eigen::Vector3d(0.0, 0.0, 0.0)},      // at the ankle, not the sole
                {5, stack.sole_corner(0, 0)}});           // no such foot
  EXPECT_EQ(stack.counters().rejected_contacts, 4u);
  EXPECT_EQ(stack.foot(0).mode, FootMode::swing);   // nothing was accepted
}

TEST(WalkingStack, TorquesOfItsOutputMapRealiseItsAccelerationsThroughTheModel) {
  Standing s;
  WalkingStack stack(s.model, test::hrp2_parameters());
  stack.update(0.0, s.q, s.v, nullptr, nullptr);
  WalkingTarget target = right_swing(stack, 0.7);
  stack.update(0.001, s.q, s.v, &target, nullptr);   // single support: 4 points, the swing level
  hqp::CascadeHqpSolver solver;
  hqp::HqpSolution solution;
  solver.solve(stack.problem(), solution);
  ASSERT_EQ(solution.status, hqp::HqpStatus::optimal) << solution.message;
  const Eigen::VectorXd& x = solution.x;
  const Eigen::VectorXd tau = stack.torque_offset() + stack.torque_matrix() * x;      // eq. 8
  const Eigen::VectorXd qdd = stack.acceleration_offset() + stack.acceleration_matrix() * x;   // eq. 10
  const DecoupledDynamics& d = stack.dynamics();
  const int nu = d.motion_dimension();
  Eigen::VectorXd generalized = d.J_f().transpose() * x.tail(x.size() - nu);
  generalized.tail(s.model.nj()) += tau;
  model::RobotData data = model::make_data(s.model);
  const Eigen::VectorXd vdot = model::forward_dynamics(s.model, data, s.q, s.v, generalized);
  EXPECT_LT((vdot.tail(s.model.nj()) - qdd).norm(), 1e-8 * (1 + qdd.norm()));
  // The left foot's points carry the robot: unilateral, about its weight in total.
  double total = 0.0;
  for (int k = 0; k < 4; ++k) {
    const double fz = x[nu + 3 * k + 2];
    EXPECT_GE(fz, -1e-9);
    total += fz;
  }
  EXPECT_NEAR(total, s.model.total_mass() * 9.81, 0.05 * s.model.total_mass() * 9.81);
}

TEST(WalkingStack, CollinearContactsAreNotASupport) {
  const SoleGeometry sole = SoleGeometry::hrp2_right();
  // Three samples along the heel edge: the foot still rotates about that edge (eq. 26): the
  // two front extremes (0 front-right, 1 front-left) go down, the heel ones are on the line.
  const auto selection = select_extremes(sole, {{-0.08, -0.045}, {-0.08, 0.0125}, {-0.08, 0.07}});
  EXPECT_EQ(selection.contact_case, ContactCase::two_points_1_3);
  EXPECT_TRUE(selection.bring_down[0]);
  EXPECT_TRUE(selection.bring_down[1]);
  EXPECT_FALSE(selection.bring_down[2]);
  EXPECT_FALSE(selection.bring_down[3]);
}

TEST(WalkingStack, BadParametersNameTheField) {
  Standing s;
  WalkingStackParameters p = test::hrp2_parameters();
  p.kp_com = -1;
  try {
    WalkingStack stack(s.model, p);
    FAIL() << "accepted a negative gain";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("kp_com"), std::string::npos) << e.what();
  }
  p = test::hrp2_parameters();
  p.feet[1] = "NO_SUCH_FOOT";
  EXPECT_THROW(WalkingStack(s.model, p), std::invalid_argument);
  p = test::hrp2_parameters();
  p.joint_damping = {1.0, 2.0};
  EXPECT_THROW(WalkingStack(s.model, p), std::invalid_argument);
  p = test::hrp2_parameters();
  p.min_support_area = 0.03;   // more than HRP-2's sole (0.19 x 0.115 m = 0.022 m^2)
  try {
    WalkingStack stack(s.model, p);
    FAIL() << "accepted a support area no foot can reach";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("min_support_area"), std::string::npos) << e.what();
  }
  p.min_support_area = 0.02;   // below it: accepted
  EXPECT_NO_THROW(WalkingStack(s.model, p));
  p = test::hrp2_parameters();
  p.min_center_depth = 0.05;   // deeper than the ankle point lies in the whole sole (0.045 m)
  try {
    WalkingStack stack(s.model, p);
    FAIL() << "accepted a centre depth no foot can reach";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("min_center_depth"), std::string::npos) << e.what();
  }
  // The robot has no defaults: parameters without take_robot() name what is missing.
  p = WalkingStackParameters();
  p.feet = test::hrp2_parameters().feet;
  p.waist = test::hrp2_parameters().waist;
  try {
    WalkingStack stack(s.model, p);
    FAIL() << "accepted a stack without a sole";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("sole_corners"), std::string::npos) << e.what();
  }
  // take_robot(): HRP-2's sole is its foot's URDF collision box.
  EXPECT_NEAR(test::hrp2_parameters().sole_height, -0.105, 1e-12);
  EXPECT_NEAR(test::hrp2_parameters().sole_corners[0].x(), 0.11, 1e-12);
  EXPECT_NEAR(test::hrp2_parameters().sole_corners[2].y(), -0.045, 1e-12);
}

TEST(WalkingStack, PointsTheDetectorNoLongerReportsLeaveTheSolver) {
  Standing s;
  WalkingStackParameters parameters = test::hrp2_parameters();
  parameters.release_time = 0.02;
  WalkingStack stack(s.model, parameters);
  std::vector<ObservedContact> contacts = touching(stack, {});
  for (int i = 0; i < 4; ++i) contacts.push_back({0, stack.sole_corner(0, i)});
  stack.update(0.0, s.q, s.v, nullptr, &contacts);
  ASSERT_EQ(stack.contact_points(), 8);
  // The right foot rolls off its outer edge: corners 2 and 3 (y = -0.045) are not reported.
  std::vector<ObservedContact> rolled = touching(stack, {{0, stack.sole_corner(0, 0)}, {0, stack.sole_corner(0, 1)}});
  stack.update(0.01, s.q, s.v, nullptr, &rolled);
  EXPECT_EQ(stack.contact_points(), 8);   // not yet: 10 ms < release_time
  stack.update(0.035, s.q, s.v, nullptr, &rolled);
  EXPECT_EQ(stack.foot(0).points.size(), 2u);
  EXPECT_EQ(stack.counters().released_points, 2u);
  // Two points left on a line: the foot rotates down again (eq. 26), it is not a support.
  EXPECT_EQ(stack.foot(0).mode, FootMode::landing);
  EXPECT_GT(stack.foot(0).selection.count(), 0);
  EXPECT_EQ(stack.counters().steps, 0u);   // not a step
  // Without a detector sample the assumed contacts stay.
  stack.update(0.5, s.q, s.v, nullptr, nullptr);
  EXPECT_EQ(stack.foot(0).points.size(), 2u);
}

// Swapping the solver must not change the command: the final minimum-norm level makes the
// solution unique, so both solvers must give the same torques, standing on 8 points and in
// single support.
TEST(WalkingStack, HcodAndCascadeGiveTheSameTorques) {
  Standing s;
  WalkingStack stack(s.model, test::hrp2_parameters());
  stack.update(0.0, s.q, s.v, nullptr, nullptr);
  for (bool single_support : {false, true}) {
    WalkingTarget target = right_swing(stack, 0.7);
    stack.update(0.001, s.q, s.v, single_support ? &target : nullptr, nullptr);
    hqp::CascadeHqpSolver cascade;
    hqp::HcodSolver hcod;
    hqp::HqpSolution a, b;
    cascade.solve(stack.problem(), a);
    hcod.solve(stack.problem(), b);
    ASSERT_EQ(a.status, hqp::HqpStatus::optimal) << a.message;
    ASSERT_EQ(b.status, hqp::HqpStatus::optimal) << b.message;
    const Eigen::VectorXd tau_a = stack.torque_offset() + stack.torque_matrix() * a.x;
    const Eigen::VectorXd tau_b = stack.torque_offset() + stack.torque_matrix() * b.x;
    std::printf("single support %d: |x_a - x_b| %.3e (|x| %.3e), |tau_a - tau_b| %.3e N m (|tau| %.3e)\n",
                single_support, (a.x - b.x).norm(), a.x.norm(), (tau_a - tau_b).norm(), tau_a.norm());
    for (std::size_t k = 0; k < a.levels.size(); ++k)
      std::printf("  level %zu violation %.3e / %.3e\n", k, a.levels[k].violation_norm, b.levels[k].violation_norm);
    EXPECT_LT((tau_a - tau_b).norm(), 1e-6 * (1 + tau_a.norm()));
  }
}

// A support foot that rolls off an edge (release_time > 0): the corner the detector stops
// reporting leaves the solver, and the points still touching take over, including one that
// was dropped before as not among the widest four: the foot stays a support on 4 points.
TEST(WalkingStack, ARolledOffCornerIsReplacedByThePointsStillTouching) {
  Standing s;
  WalkingStackParameters parameters = test::hrp2_parameters();
  parameters.release_time = 0.02;
  WalkingStack stack(s.model, parameters);
  stack.update(0.0, s.q, s.v, nullptr, nullptr);
  const Eigen::Vector3d toe_outer = stack.sole_corner(0, 0);
  const Eigen::Vector3d mid_front = 0.5 * (stack.sole_corner(0, 0) + stack.sole_corner(0, 1));
  std::vector<ObservedContact> all = touching(stack, {{0, stack.sole_corner(0, 0)}, {0, stack.sole_corner(0, 1)},
                                                      {0, stack.sole_corner(0, 2)}, {0, stack.sole_corner(0, 3)},
                                                      {0, mid_front}});
  stack.update(0.001, s.q, s.v, nullptr, &all);
  ASSERT_EQ(stack.foot(0).points.size(), 4u);   // the four corners: the widest
  // The outer toe stops touching; the others are still reported.
  std::vector<ObservedContact> rolled;
  for (const auto& c : all)
    if (!(c.foot == 0 && (c.local - toe_outer).norm() < 1e-9)) rolled.push_back(c);
  for (double t = 0.002; t <= 0.030; t += 0.001) stack.update(t, s.q, s.v, nullptr, &rolled);
  EXPECT_EQ(stack.counters().released_points, 1u);
  EXPECT_EQ(stack.foot(0).mode, FootMode::support);
  ASSERT_EQ(stack.foot(0).points.size(), 4u);
  bool has_mid = false, has_toe = false;
  for (const auto& p : stack.foot(0).points) {
    has_mid = has_mid || (p - mid_front).norm() < 1e-9;
    has_toe = has_toe || (p - toe_outer).norm() < 1e-9;
  }
  EXPECT_TRUE(has_mid);
  EXPECT_FALSE(has_toe);
}

// The CoM velocity the stack publishes (walking_status.com_velocity_measured) is the time
// derivative of the CoM it publishes: a central difference along a random motion.
TEST(WalkingStack, TheMeasuredCoMVelocityIsTheCoMsDerivative) {
  Standing s;
  std::mt19937_64 rng(7);
  const Eigen::VectorXd v = model::random_velocity(s.model, rng, 0.5);
  WalkingStack stack(s.model, test::hrp2_parameters());
  stack.update(0.0, s.q, v, nullptr, nullptr);
  const Eigen::Vector3d velocity = stack.com_velocity();
  const double dt = 1e-6;
  model::RobotData data = model::make_data(s.model);
  model::forward_kinematics(s.model, data, model::integrate(s.model, s.q, v, dt));
  const Eigen::Vector3d ahead = model::center_of_mass(s.model, data);
  model::forward_kinematics(s.model, data, model::integrate(s.model, s.q, v, -dt));
  const Eigen::Vector3d behind = model::center_of_mass(s.model, data);
  ASSERT_GT(velocity.norm(), 0.05);   // the motion moves the CoM
  EXPECT_LT((velocity - (ahead - behind) / (2 * dt)).norm(), 1e-6) << velocity.transpose();
}
