// Heap allocations of the walking stack's tick (its own executable: test/support's counter
// replaces malloc and operator new; Eigen allocates with malloc). A tick whose problem layout (contact points,
// levels, rows) is that of the tick before allocates nothing, with the HQP solve included.
#include <gtest/gtest.h>

#include <cmath>

#include "foothold/hqp/cascade.hpp"
#include "foothold/hqp/hcod.hpp"
#include "foothold/hqp/solution.hpp"
#include "foothold/model/robot_model.hpp"
#include "foothold/stack/walking_stack.hpp"
#include "standing.hpp"

#include "support/allocation_counter.hpp"   // counts operator new and malloc while enabled

using namespace foothold;
using namespace foothold::stack;

namespace {

// Count from the start: the tests compare the count before and after the ticks they measure.
const bool counting_on = (foothold::test::count_allocations = true);

void* volatile escape = nullptr;

// A state that changes from tick to tick (the joints move a little), so that every value of
// the problem is recomputed, not only copied.
void move(stack::test::Standing& s, int tick) {
  const int nj = s.model.nj();
  for (int j = 0; j < nj; ++j) s.v[6 + j] = 0.01 * std::sin(0.01 * tick + j);
  s.q.tail(nj) += 0.001 * s.v.tail(nj);
}

// The generator's single support on the left foot: the right one lands `ahead` m forward at
// 0.7 s.
WalkingTarget right_step(const WalkingStack& stack, double ahead) {
  WalkingTarget target;
  target.com = Eigen::Vector3d(0, 0.05, 0.8085);
  target.swing_foot = 0;
  target.has_landing[0] = true;
  target.landing[0].translation() = stack.foot_placement(0).translation + Eigen::Vector3d(ahead, 0, -0.105);
  target.landing_time[0] = 0.7;
  return target;
}

std::vector<ObservedContact> corners(const WalkingStack& stack, std::initializer_list<int> feet) {
  std::vector<ObservedContact> contacts;
  for (int f : feet)
    for (int i = 0; i < 4; ++i) contacts.push_back({f, stack.sole_corner(f, i)});
  return contacts;
}

}  // namespace

TEST(Allocation, CounterSeesEigenAndNew) {
  long before = foothold::test::allocations.load();
  Eigen::VectorXd v = Eigen::VectorXd::Random(100);
  escape = v.data();
  EXPECT_GE(foothold::test::allocations.load() - before, 1);
  before = foothold::test::allocations.load();
  auto* p = new int(3);
  escape = p;
  delete p;
  EXPECT_GE(foothold::test::allocations.load() - before, 1);
}

TEST(Allocation, AStandingTickWithItsHqpSolveAllocatesNothing) {
  stack::test::Standing s;
  WalkingStack stack(s.model, stack::test::hrp2_parameters());
  const std::vector<ObservedContact> contacts = corners(stack, {0, 1});
  hqp::HcodSolver hcod;
  hqp::CascadeHqpSolver cascade;
  hqp::HqpSolution hcod_solution, cascade_solution;
  for (int tick = 0; tick < 3; ++tick) {   // sizes the stack and both solvers
    stack.update(0.001 * tick, s.q, s.v, nullptr, &contacts);
    hcod.solve(stack.problem(), hcod_solution);
    cascade.solve(stack.problem(), cascade_solution);
  }
  const long before = foothold::test::allocations.load();
  for (int tick = 3; tick < 203; ++tick) {
    move(s, tick);
    stack.update(0.001 * tick, s.q, s.v, nullptr, &contacts);
    hcod.solve(stack.problem(), hcod_solution);
    cascade.solve(stack.problem(), cascade_solution);
  }
  EXPECT_EQ(foothold::test::allocations.load() - before, 0) << "in 200 ticks";
  EXPECT_EQ(stack.contact_points(), 8);
  EXPECT_EQ(hcod_solution.status, hqp::HqpStatus::optimal) << hcod_solution.message;
  EXPECT_EQ(cascade_solution.status, hqp::HqpStatus::optimal) << cascade_solution.message;
}

TEST(Allocation, ASwingTickAllocatesNothing) {
  // Single support on the left foot while the right one swings through both phases of eq. 24
  // (no contact reported for it): the swing level's reference changes every tick.
  stack::test::Standing s;
  WalkingStack stack(s.model, stack::test::hrp2_parameters());
  const WalkingTarget target = right_step(stack, 0.15);
  const std::vector<ObservedContact> left = corners(stack, {1});
  hqp::HcodSolver hcod;
  hqp::HqpSolution solution;
  for (int tick = 0; tick < 3; ++tick) {
    stack.update(0.001 * tick, s.q, s.v, tick == 0 ? nullptr : &target, &left);
    hcod.solve(stack.problem(), solution);
  }
  ASSERT_EQ(stack.foot(0).mode, FootMode::swing);
  const long before = foothold::test::allocations.load();
  for (int tick = 3; tick < 650; ++tick) {
    move(s, tick);
    stack.update(0.001 * tick, s.q, s.v, &target, &left);
    hcod.solve(stack.problem(), solution);
  }
  EXPECT_EQ(foothold::test::allocations.load() - before, 0) << "in 647 ticks";
  EXPECT_EQ(stack.foot(0).mode, FootMode::swing);
  EXPECT_EQ(stack.contact_points(), 4);
}

TEST(Allocation, ALandingTickAllocatesNothingOnceItsPointsAreKnown) {
  // The right foot comes down on one point, then on two (eq. 25, then eq. 26): at every tick
  // the stack classifies the points again and brings the selected extremes down. Only the
  // ticks where a point appears change the layout; the others allocate nothing.
  stack::test::Standing s;
  WalkingStack stack(s.model, stack::test::hrp2_parameters());
  const WalkingTarget target = right_step(stack, 0.0);
  hqp::HcodSolver hcod;
  hqp::HqpSolution solution;
  std::vector<ObservedContact> contacts = corners(stack, {1});
  stack.update(0.0, s.q, s.v, nullptr, &contacts);
  stack.update(0.001, s.q, s.v, &target, &contacts);
  ASSERT_EQ(stack.foot(0).mode, FootMode::swing);
  const Eigen::Vector3d heel_outer = stack.sole_corner(0, 3), heel_inner = stack.sole_corner(0, 2);
  const std::vector<std::vector<ObservedContact>> touches = {{{0, heel_outer}}, {{0, heel_outer}, {0, heel_inner}}};
  int tick = 500;
  for (std::size_t phase = 0; phase < touches.size(); ++phase) {
    contacts = corners(stack, {1});
    contacts.insert(contacts.end(), touches[phase].begin(), touches[phase].end());
    for (int k = 0; k < 3; ++k, ++tick) {   // the point arrives: the layout changes
      stack.update(0.001 * tick, s.q, s.v, &target, &contacts);
      hcod.solve(stack.problem(), solution);
    }
    ASSERT_EQ(stack.foot(0).mode, FootMode::landing) << "phase " << phase;
    const long before = foothold::test::allocations.load();
    for (int k = 0; k < 100; ++k, ++tick) {
      move(s, tick);
      stack.update(0.001 * tick, s.q, s.v, &target, &contacts);
      hcod.solve(stack.problem(), solution);
    }
    EXPECT_EQ(foothold::test::allocations.load() - before, 0) << "in 100 landing ticks, phase " << phase;
    EXPECT_EQ(stack.foot(0).mode, FootMode::landing);
    EXPECT_EQ(stack.foot(0).first_case, ContactCase::one_point);
    // It rotates about the one point, then about the two.
    EXPECT_GE(stack.foot(0).pivots[0], 0);
    EXPECT_EQ(stack.foot(0).pivots[1] >= 0, phase == 1) << "phase " << phase;
    EXPECT_EQ(stack.foot(0).solver_points(), static_cast<int>(phase) + 1);
    EXPECT_GT(stack.foot(0).selection.count(), 0) << "extremes still coming down";
  }
}
