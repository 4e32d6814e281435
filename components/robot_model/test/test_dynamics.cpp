// Dynamics: CRBA vs RNEA, gravity, energy balance, forward dynamics, free fall.
#include <Eigen/Eigenvalues>

#include "test_support.hpp"

namespace foothold::model {
namespace {

constexpr int kSamples = 100;

class Dynamics : public ::testing::TestWithParam<std::string> {
 protected:
  void SetUp() override {
    if (GetParam() == "jvrc1" && test::jvrc1Path().empty()) GTEST_SKIP() << "jvrc1.urdf not found";
    model_ = std::make_unique<RobotModel>(test::loadNamed(GetParam()));
  }
  std::unique_ptr<RobotModel> model_;
};

double relativeError(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b) {
  return (a - b).norm() / std::max(1.0, b.norm());
}

TEST_P(Dynamics, MassMatrixIsSymmetricPositiveDefinite) {
  const RobotModel& model = *model_;
  RobotData data = make_data(model);
  std::mt19937_64 rng(1);
  for (int s = 0; s < kSamples; ++s) {
    const Eigen::MatrixXd A = crba(model, data, random_configuration(model, rng));
    ASSERT_LT((A - A.transpose()).norm(), 1e-12 * A.norm());
    const Eigen::VectorXd eig = Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(A).eigenvalues();
    ASSERT_GT(eig.minCoeff(), 0.0) << "sample " << s;
    // Base block = total spatial inertia: mass on the translational diagonal.
    ASSERT_NEAR(A(0, 0), model.total_mass(), 1e-12 * model.total_mass());
  }
}

TEST_P(Dynamics, MassMatrixColumnsMatchRnea) {
  const RobotModel& model = *model_;
  RobotData data = make_data(model);
  std::mt19937_64 rng(2);
  for (int s = 0; s < kSamples; ++s) {
    const Eigen::VectorXd q = random_configuration(model, rng);
    const Eigen::VectorXd v = random_velocity(model, rng, 1.5);
    const Eigen::MatrixXd A = crba(model, data, q);
    const Eigen::VectorXd b = nonlinear_effects(model, data, q, v);
    Eigen::MatrixXd A_rnea(model.nv(), model.nv());
    for (int i = 0; i < model.nv(); ++i) {
      // A e_i = rnea(q, v, e_i) - rnea(q, v, 0) since RNEA is affine in vdot.
      A_rnea.col(i) = rnea(model, data, q, v, Eigen::VectorXd::Unit(model.nv(), i)) - b;
    }
    ASSERT_LT(relativeError(A_rnea, A), 1e-12) << "sample " << s;
  }
}

TEST_P(Dynamics, BiasAtRestIsGravityAndQuadraticInVelocity) {
  const RobotModel& model = *model_;
  RobotData data = make_data(model);
  std::mt19937_64 rng(3);
  const Eigen::VectorXd zero = Eigen::VectorXd::Zero(model.nv());
  for (int s = 0; s < kSamples; ++s) {
    const Eigen::VectorXd q = random_configuration(model, rng);
    const Eigen::VectorXd v = random_velocity(model, rng, 1.5);
    const Eigen::VectorXd g = generalized_gravity(model, data, q);
    ASSERT_LT(relativeError(nonlinear_effects(model, data, q, zero), g), 1e-13);
    ASSERT_LT(relativeError(rnea(model, data, q, zero, zero), g), 1e-13);
    const Eigen::VectorXd c1 = nonlinear_effects(model, data, q, v) - g;
    const Eigen::VectorXd c2 = nonlinear_effects(model, data, q, 2.0 * v) - g;
    ASSERT_LT(relativeError(c2, 4.0 * c1), 1e-11);
    // Gravity on the base: total weight, expressed in the base frame.
    const Eigen::Matrix3d R = base_placement(q).rotation;
    ASSERT_LT((g.head<3>() + R.transpose() * (model.total_mass() * model.gravity())).norm(), 1e-10);
  }
}

TEST_P(Dynamics, GravityIsGradientOfPotential) {
  const RobotModel& model = *model_;
  RobotData data = make_data(model), other = make_data(model);
  std::mt19937_64 rng(4);
  const double h = 1e-6;
  auto potential = [&](const Eigen::VectorXd& q) {
    forward_kinematics(model, other, q);
    return -model.total_mass() * model.gravity().dot(center_of_mass(model, other));
  };
  for (int s = 0; s < kSamples; ++s) {
    const Eigen::VectorXd q = random_configuration(model, rng);
    const Eigen::VectorXd v = random_velocity(model, rng, 1.0);
    const double dU_fd = (potential(integrate(model, q, v, h)) - potential(integrate(model, q, v, -h))) / (2 * h);
    ASSERT_NEAR(v.dot(generalized_gravity(model, data, q)), dU_fd, 1e-6 * std::max(1.0, std::abs(dU_fd)));
  }
}

TEST_P(Dynamics, KineticEnergyBalance) {
  // Along the motion vdot = A^-1 (tau - b): d/dt (1/2 v^T A v) = v^T (tau - g).
  // Fails if A, the Coriolis part of b, or their consistency is wrong.
  const RobotModel& model = *model_;
  RobotData data = make_data(model);
  std::mt19937_64 rng(5);
  const double h = 1e-5;
  for (int s = 0; s < kSamples; ++s) {
    const Eigen::VectorXd q = random_configuration(model, rng);
    const Eigen::VectorXd v = random_velocity(model, rng, 1.5);
    const Eigen::VectorXd tau = random_velocity(model, rng, 5.0);
    const Eigen::MatrixXd A = crba(model, data, q);
    ASSERT_NEAR(kinetic_energy(model, data, q, v), 0.5 * v.dot(A * v), 1e-12 * std::max(1.0, v.dot(A * v)));
    const Eigen::VectorXd vdot = forward_dynamics(model, data, q, v, tau);
    const Eigen::VectorXd g = generalized_gravity(model, data, q);
    auto energy = [&](double t) {
      const Eigen::VectorXd qt = integrate(model, q, v * t + vdot * (0.5 * t * t), 1.0);
      return kinetic_energy(model, data, qt, v + vdot * t);
    };
    // Richardson extrapolation of central differences: the light fingers of jvrc1 give
    // |vdot| ~ 1e5, whose O(h^2) truncation error would otherwise dominate.
    const double d_h = (energy(h) - energy(-h)) / (2 * h);
    const double d_half = (energy(h / 2) - energy(-h / 2)) / h;
    const double power_fd = (4.0 * d_half - d_h) / 3.0;
    const double power = v.dot(tau - g);
    ASSERT_NEAR(power_fd, power, 1e-6 * std::max(1.0, std::abs(power))) << "sample " << s;
  }
}

TEST_P(Dynamics, ForwardDynamicsInvertsRnea) {
  const RobotModel& model = *model_;
  RobotData data = make_data(model);
  std::mt19937_64 rng(6);
  for (int s = 0; s < kSamples; ++s) {
    const Eigen::VectorXd q = random_configuration(model, rng);
    const Eigen::VectorXd v = random_velocity(model, rng, 1.5);
    const Eigen::VectorXd tau = random_velocity(model, rng, 10.0);
    const Eigen::VectorXd vdot = forward_dynamics(model, data, q, v, tau);
    ASSERT_LT(relativeError(rnea(model, data, q, v, vdot), tau), 1e-9);
  }
}

TEST_P(Dynamics, UnactuatedRobotFallsWithGravity) {
  // With zero generalized forces the CoM accelerates at g whatever the joint motion.
  const RobotModel& model = *model_;
  RobotData data = make_data(model);
  std::mt19937_64 rng(8);
  const Eigen::VectorXd zero = Eigen::VectorXd::Zero(model.nv());
  for (int s = 0; s < kSamples; ++s) {
    const Eigen::VectorXd q = random_configuration(model, rng);
    const Eigen::VectorXd v = random_velocity(model, rng, 1.5);
    const Eigen::VectorXd vdot = forward_dynamics(model, data, q, v, zero);
    forward_kinematics(model, data, q, v);
    const Eigen::Vector3d com_acc = com_jacobian(model, data) * vdot + com_drift(model, data);
    ASSERT_LT((com_acc - model.gravity()).norm(), 1e-8) << "sample " << s;
  }
}

INSTANTIATE_TEST_SUITE_P(Models, Dynamics, ::testing::Values("pendulum", "tree", "hrp2", "jvrc1"),
                         [](const auto& info) { return info.param; });

}  // namespace
}  // namespace foothold::model
