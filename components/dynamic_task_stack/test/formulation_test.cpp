// The formulation orders levels and assembles the rows of their active tasks; the walking
// stack's levels are the paper's; the contact force transition is the ramp it says.
#include <cmath>
#include <limits>

#include <gtest/gtest.h>

#include "foothold/stack/formulation.hpp"
#include "foothold/stack/stack_tasks.hpp"
#include "foothold/stack/walking_stack.hpp"
#include "standing.hpp"

using namespace foothold;
using namespace foothold::stack;

namespace {

/// Writes `rows` rows whose lower bound is `value`.
class ConstantRows final : public StackTask {
 public:
  ConstantRows(const char* name, int rows, double value) : StackTask(name), rows_(rows), value_(value) {}
  void write(const TaskContext&, LevelRows& rows) override {
    for (int i = 0; i < rows_; ++i) rows.new_row(value_, value_)[0] = 1.0;
  }

 private:
  int rows_;
  double value_;
};

struct Fixture {
  test::Standing standing;
  model::RobotData data = model::make_data(standing.model);
  DecoupledDynamics dynamics;
  DynamicsMaps maps;
  TaskContext context() {
    return TaskContext{0.0, standing.model, data, standing.q, standing.v, dynamics, maps, 4, 0};
  }
};

}  // namespace

TEST(Formulation, LevelsInOrderWithTheRowsOfTheirActiveTasksOnly) {
  Fixture fixture;
  Formulation formulation;
  formulation.add_level("first");
  formulation.add_level("second");
  formulation.add_level("third");
  ConstantRows a("a", 2, 1.0), b("b", 1, 2.0), c("c", 3, 3.0), d("d", 1, 4.0);
  formulation.add_task("first", a);
  formulation.add_task("first", b);
  formulation.add_task("second", c);
  formulation.add_task("third", d);
  EXPECT_EQ(formulation.level_names(), (std::vector<std::string>{"first", "second", "third"}));

  hqp::HqpProblem problem;
  formulation.build(fixture.context(), problem);
  ASSERT_EQ(problem.levels.size(), 3u);
  EXPECT_EQ(problem.num_variables, 4);
  ASSERT_EQ(problem.levels[0].A.rows(), 3);   // a's two rows, then b's
  EXPECT_EQ(problem.levels[0].lower[0], 1.0);
  EXPECT_EQ(problem.levels[0].lower[2], 2.0);

  c.set_active(false);   // a level none of whose tasks acts is left out
  b.set_active(false);
  formulation.build(fixture.context(), problem);
  ASSERT_EQ(problem.levels.size(), 2u);
  EXPECT_EQ(problem.levels[0].name, "first");
  EXPECT_EQ(problem.levels[0].A.rows(), 2);
  EXPECT_EQ(problem.levels[1].name, "third");

  EXPECT_TRUE(formulation.remove_task(d));
  EXPECT_FALSE(formulation.remove_task(d));
  formulation.build(fixture.context(), problem);
  EXPECT_EQ(problem.levels.size(), 1u);
}

TEST(Formulation, RefusesADuplicateLevelAnUnknownLevelAndATaskTwice) {
  Formulation formulation;
  formulation.add_level("only");
  EXPECT_THROW(formulation.add_level("only"), std::invalid_argument);
  ConstantRows a("a", 1, 0.0);
  EXPECT_THROW(formulation.add_task("missing", a), std::invalid_argument);
  formulation.add_task("only", a);
  EXPECT_THROW(formulation.add_task("only", a), std::invalid_argument);
}

TEST(ContactForces, ACapRampsInFromEntryAndDownBeforeLiftOff) {
  const double weight = 500.0, inf = std::numeric_limits<double>::infinity();
  tasks::ContactForces forces(0.6, 0.03, 0.08, weight);
  forces.add_point(1.000, 1.000, inf);   // just entered: the floor of 2 % of the weight
  forces.add_point(1.015, 1.000, inf);   // half way up the 30 ms ramp
  forces.add_point(1.100, 1.000, inf);   // ramped in: no cap
  forces.add_point(1.100, 1.000, 0.04);  // unloading, half the 80 ms left
  forces.add_point(1.100, 1.000, 0.0);   // at lift-off: the floor
  const auto& caps = forces.caps();
  ASSERT_EQ(caps.size(), 5u);
  EXPECT_DOUBLE_EQ(caps[0], 0.02 * weight);
  EXPECT_NEAR(caps[1], 0.5 * weight, 1e-9);
  EXPECT_EQ(caps[2], inf);
  EXPECT_NEAR(caps[3], 0.5 * weight, 1e-9);
  EXPECT_DOUBLE_EQ(caps[4], 0.02 * weight);
  forces.clear();
  EXPECT_TRUE(forces.caps().empty());
}

// On tilted ground (a foot landed on a tilted 3D footstep) the unilateral row and the
// friction pyramid are taken along the ground's normal; on level ground they are the world-z
// rows of before, value for value.
TEST(ContactForces, ThePyramidFollowsTheGroundsNormal) {
  const double inf = std::numeric_limits<double>::infinity(), mu = 0.3, tilt = 0.4;
  Fixture fixture;
  const Eigen::Vector3d n(-std::sin(tilt), 0.0, std::cos(tilt));   // a slope rising along +x
  tasks::ContactForces forces(mu, 0.03, 0.08, 500.0);
  forces.add_point(1.0, -inf, inf, n);
  forces.add_point(1.0, -inf, inf);   // level ground
  Formulation formulation;
  formulation.add_level("contacts");
  formulation.add_task("contacts", forces);
  hqp::HqpProblem problem;
  TaskContext context = fixture.context();
  context.nu = 0;
  context.nf = 6;
  formulation.build(context, problem);
  ASSERT_EQ(problem.levels.size(), 1u);
  const auto& level = problem.levels[0];
  ASSERT_EQ(level.A.rows(), 10);   // 1 + 4 rows per point
  auto feasible = [&](const Eigen::Vector3d& f0, const Eigen::Vector3d& f1) {
    Eigen::VectorXd x(6);
    x << f0, f1;
    const Eigen::VectorXd Ax = level.A * x;
    for (Eigen::Index r = 0; r < Ax.size(); ++r)
      if (Ax[r] < level.lower[r] - 1e-9 || Ax[r] > level.upper[r] + 1e-9) return false;
    return true;
  };
  const Eigen::Vector3d up(0, 0, 100);
  EXPECT_TRUE(feasible(100 * n, up));   // along the normal
  // Straight up on the slope: 0.4 rad from its normal, beyond atan(0.3) = 0.29 rad.
  EXPECT_FALSE(feasible(up, up));
  // 0.25 rad from the normal, towards the slope's uphill: inside the pyramid.
  const Eigen::Vector3d uphill(std::cos(tilt), 0.0, std::sin(tilt));
  EXPECT_TRUE(feasible(100 * (std::cos(0.25) * n + std::sin(0.25) * uphill), up));
  EXPECT_FALSE(feasible(-100 * n, up));   // pulling
  // The level point: the world-z rows of the paper, exactly.
  EXPECT_EQ(level.A.row(5).segment(3, 3), Eigen::RowVector3d(0, 0, 1));
  EXPECT_EQ(level.A.row(6).segment(3, 3), Eigen::RowVector3d(1, 0, -mu));
  EXPECT_FALSE(feasible(100 * n, Eigen::Vector3d(40, 0, 100)));   // beyond mu on level ground
}

TEST(WalkingStack, ItsLevelsAreThePapersHierarchy) {
  test::Standing standing;
  WalkingStack stack(standing.model, test::hrp2_parameters());
  EXPECT_EQ(stack.formulation().level_names(),
            (std::vector<std::string>{"dynamics", "contact_and_limits", "com", "waist", "swing_foot",
                                      "foot_extremes", "posture"}));
  stack.update(0.0, standing.q, standing.v, nullptr, nullptr);
  // Standing: no swing and no landing, so those two levels are left out of the problem.
  std::vector<std::string> built;
  for (const auto& level : stack.problem().levels) built.push_back(level.name);
  EXPECT_EQ(built, (std::vector<std::string>{"dynamics", "contact_and_limits", "com", "waist", "posture"}));
}
