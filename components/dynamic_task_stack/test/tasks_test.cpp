// Task references: the PD law is critically damped; eq. (24) reaches its target on time; the
// hold rule; the two-phase swing of section IV-C.
#include <gtest/gtest.h>

#include "foothold/stack/tasks.hpp"

using namespace foothold::stack;

TEST(PdTask, CriticallyDampedOnTheSelectedAxesOnly) {
  Eigen::VectorXd axes(6);
  axes << 0, 0, 1, 1, 1, 0;   // waist: z, roll, pitch
  PdTask task(100.0, axes);
  EXPECT_DOUBLE_EQ(task.kv(), 20.0);
  ASSERT_EQ(task.selected().size(), 3);
  // A double integrator e'' = edd* from e = 1: no overshoot, and e(t) = (1 + w t) e^-wt.
  double e = 1.0, rate = 0.0;
  const double dt = 1e-4, w = 10.0;
  double min_e = 1.0;
  for (int k = 1; k <= 10000; ++k) {
    Eigen::VectorXd error = Eigen::VectorXd::Zero(6), error_rate = Eigen::VectorXd::Zero(6);
    error[3] = e;
    error_rate[3] = rate;
    const double a = task.reference(error, error_rate)[1];   // row 3 is the 2nd selected
    rate += a * dt;
    e += rate * dt;
    min_e = std::min(min_e, e);
    if (k == 2000) {
      EXPECT_NEAR(e, (1 + w * 0.2) * std::exp(-w * 0.2), 2e-3);
    }
  }
  EXPECT_GT(min_e, -1e-6);   // critically damped: never crosses zero
  Eigen::MatrixXd J = Eigen::MatrixXd::Identity(6, 8);
  EXPECT_EQ(task.select(J).row(0), J.row(2));
  EXPECT_THROW(PdTask(-1.0, axes), std::invalid_argument);
  EXPECT_THROW(PdTask(1.0, Eigen::VectorXd::Zero(3)), std::invalid_argument);
}

TEST(InterpolationTask, Eq24ReachesTheTargetOnTimeAndHoldsNearTheEnd) {
  InterpolationTask task(0.005);
  Eigen::Vector3d x(0, 0, 0), v(0.1, 0, 0.2);
  const Eigen::Vector3d target(0.3, 0.05, 0.0), target_velocity = Eigen::Vector3d::Zero();
  const double T = 0.7, dt = 1e-4;
  Eigen::Vector3d last;
  for (double t = 0; t < T - 1e-9; t += dt) {
    last = task.reference(x, v, target, target_velocity, T - t);
    v += last * dt;
    x += v * dt;
  }
  EXPECT_LT((x - target).norm(), 1e-3);
  EXPECT_LT(v.norm(), 2e-2);
  // Below the threshold the previous value is returned, whatever the state.
  const Eigen::Vector3d held = task.reference(Eigen::Vector3d(5, 5, 5), v, target, target_velocity, 0.001);
  EXPECT_EQ(held, last);
}

TEST(SwingFootTask, PassesTheMidPointAtTheStepHeightAndLands) {
  SwingFootTask swing(0.05);
  const Eigen::Vector3d lift(0.0, -0.1, 0.0), land(0.2, -0.1, 0.02);
  swing.start(lift, land, 1.0, 1.7);
  EXPECT_TRUE(swing.mid_point().isApprox(Eigen::Vector3d(0.1, -0.1, 0.07)));
  Eigen::Vector3d x = lift, v = Eigen::Vector3d::Zero();
  const double dt = 1e-4;
  Eigen::Vector3d at_mid = Eigen::Vector3d::Zero();
  bool mid_seen = false;
  for (double t = 1.0; t < 1.7 - 1e-9; t += dt) {
    if (!mid_seen && swing.in_second_phase(t)) {
      at_mid = x;
      mid_seen = true;
    }
    v += swing.reference(t, x, v) * dt;
    x += v * dt;
  }
  ASSERT_TRUE(mid_seen);
  EXPECT_LT((at_mid - swing.mid_point()).norm(), 2e-3);
  EXPECT_LT((x - land).norm(), 1e-3);
}
