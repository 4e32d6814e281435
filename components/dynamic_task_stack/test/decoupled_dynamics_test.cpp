// Section II on the HRP-2-class robot: eq. 12 (kernel basis and drift for 1, 2, 3, 4 contact
// points, against a direct computation with the points' own Jacobians), and eqs. 7, 8, 10
// against the model's forward dynamics.
#include <gtest/gtest.h>

#include <random>

#include <Eigen/LU>
#include <Eigen/SVD>

#include "foothold/model/robot_model.hpp"
#include "foothold/stack/decoupled_dynamics.hpp"

using namespace foothold;
using namespace foothold::stack;

namespace {

const std::vector<Eigen::Vector3d> kRightSole = {
    {0.11, 0.07, -0.105}, {-0.08, -0.045, -0.105}, {0.11, -0.045, -0.105}, {-0.08, 0.07, -0.105}};

model::RobotModel hrp2() {
  return model::RobotModel::from_urdf_file(std::string(FOOTHOLD_SOURCE_DIR) +
                                         "/sim/robots/hrp2/hrp2.urdf");
}

/// The contact body of `frame` with the first `count` of `local_points` (frame coordinates).
ContactBody contact_body(const model::RobotModel& m, const model::RobotData& data,
                         model::FrameIndex frame, const std::vector<Eigen::Vector3d>& local_points,
                         std::size_t count) {
  ContactBody body;
  body.jacobian.resize(6, m.nv());
  model::frame_jacobian(m, data, frame, model::ReferenceFrame::LocalWorldAligned, body.jacobian);
  body.drift = model::frame_drift(m, data, frame, model::ReferenceFrame::LocalWorldAligned);
  body.angular_velocity =
      model::frame_velocity(m, data, frame, model::ReferenceFrame::LocalWorldAligned).angular;
  const Eigen::Matrix3d R = model::frame_placement(data, frame).rotation;
  for (std::size_t i = 0; i < count; ++i) body.points.push_back(R * local_points[i]);
  return body;
}

Eigen::MatrixXd orthonormal_kernel(const Eigen::MatrixXd& M) {
  Eigen::FullPivLU<Eigen::MatrixXd> lu(M);
  lu.setThreshold(1e-10);
  const Eigen::MatrixXd K = lu.kernel();
  return Eigen::HouseholderQR<Eigen::MatrixXd>(K).householderQ() *
         Eigen::MatrixXd::Identity(K.rows(), K.cols());
}

}  // namespace

class KernelAndDrift : public ::testing::TestWithParam<int> {};

TEST_P(KernelAndDrift, MatchADirectComputationWithThePointJacobians) {
  const std::size_t points = static_cast<std::size_t>(GetParam());
  const int expected_rank = points == 1 ? 3 : points == 2 ? 5 : 6;
  const model::RobotModel m = hrp2();
  model::RobotData data = model::make_data(m);
  const model::FrameIndex foot = m.frame_index("RLEG_LINK5");
  std::mt19937_64 rng(7 + points);
  DecoupledDynamics dynamics;
  for (int sample = 0; sample < 20; ++sample) {
    const Eigen::VectorXd q = model::random_configuration(m, rng);
    const Eigen::VectorXd v = model::random_velocity(m, rng, 1.0);
    model::forward_kinematics(m, data, q, v);
    const Eigen::MatrixXd A = model::crba(m, data, q);
    const Eigen::VectorXd b = model::nonlinear_effects(m, data, q, v);
    dynamics.compute(A, b, {contact_body(m, data, foot, kRightSole, points)});

    // Direct: each point's own Jacobian and classical drift.
    Eigen::MatrixXd J_direct(3 * points, m.nv());
    Eigen::VectorXd drift_direct(3 * points);
    for (std::size_t i = 0; i < points; ++i) {
      Eigen::MatrixXd J(3, m.nv());
      model::point_jacobian(m, data, foot, kRightSole[i], J);
      J_direct.middleRows(3 * static_cast<Eigen::Index>(i), 3) = J;
      drift_direct.segment<3>(3 * static_cast<Eigen::Index>(i)) = model::point_drift(m, data, foot, kRightSole[i]);
    }
    ASSERT_LT((dynamics.J_f() - J_direct).norm(), 1e-10 * (1 + J_direct.norm()));
    ASSERT_LT((dynamics.drift_f() - drift_direct).norm(), 1e-9 * (1 + drift_direct.norm()));

    // V: orthonormal basis of ker(J_f B), of the dimension eq. 12 predicts.
    ASSERT_EQ(dynamics.rank(), expected_rank) << points << " points";
    const Eigen::MatrixXd& V = dynamics.V();
    ASSERT_EQ(V.cols(), m.nv() - expected_rank);
    ASSERT_LT((V.transpose() * V - Eigen::MatrixXd::Identity(V.cols(), V.cols())).norm(), 1e-10);
    const Eigen::MatrixXd G_direct = J_direct * dynamics.B();
    ASSERT_LT((G_direct * V).norm(), 1e-9 * G_direct.norm());
    const Eigen::MatrixXd N = orthonormal_kernel(G_direct);
    ASSERT_LT((V * V.transpose() - N * N.transpose()).norm(), 1e-8);   // same subspace

    // delta_c = -G^+ drift.
    const Eigen::VectorXd delta_direct =
        -G_direct.completeOrthogonalDecomposition().pseudoInverse() * drift_direct;
    ASSERT_LT((dynamics.delta_c() - delta_direct).norm(), 1e-8 * (1 + delta_direct.norm()));
  }
}

INSTANTIATE_TEST_SUITE_P(Points, KernelAndDrift, ::testing::Values(1, 2, 3, 4),
                         [](const auto& param_info) { return std::to_string(param_info.param) + "_points"; });

TEST(DecoupledDynamics, TorquesOfEq8ReproduceTheAccelerationsOfEq10) {
  const model::RobotModel m = hrp2();
  model::RobotData data = model::make_data(m);
  std::vector<Eigen::Vector3d> left_sole = kRightSole;
  for (auto& p : left_sole) p.y() = -p.y();
  std::mt19937_64 rng(99);
  std::normal_distribution<double> normal;
  DecoupledDynamics dynamics;
  for (int sample = 0; sample < 20; ++sample) {
    const Eigen::VectorXd q = model::random_configuration(m, rng);
    // A velocity the contacts allow (the points at rest), else no acceleration can keep them
    // at rest: project a random one on ker J_f.
    model::forward_kinematics(m, data, q);
    Eigen::MatrixXd J_f(15, m.nv());
    for (int i = 0; i < 5; ++i) {
      Eigen::MatrixXd J(3, m.nv());
      model::point_jacobian(m, data, m.frame_index(i < 4 ? "RLEG_LINK5" : "LLEG_LINK5"),
                            i < 4 ? kRightSole[static_cast<std::size_t>(i)] : left_sole[0], J);
      J_f.middleRows(3 * i, 3) = J;
    }
    const Eigen::VectorXd v_random = model::random_velocity(m, rng, 1.0);
    const Eigen::VectorXd v =
        v_random - J_f.completeOrthogonalDecomposition().pseudoInverse() * (J_f * v_random);
    model::forward_kinematics(m, data, q, v);
    const Eigen::MatrixXd A = model::crba(m, data, q);
    const Eigen::VectorXd b = model::nonlinear_effects(m, data, q, v);
    // 4 points on the right foot, 1 on the left one: rank 6 + 3.
    dynamics.compute(A, b, {contact_body(m, data, m.frame_index("RLEG_LINK5"), kRightSole, 4),
                            contact_body(m, data, m.frame_index("LLEG_LINK5"), left_sole, 1)});
    ASSERT_EQ(dynamics.rank(), 9);
    // Any forces; u from the torque-free rows (7) (least squares: exactly, they are 6 rows).
    Eigen::VectorXd f(dynamics.contact_dimension());
    for (auto& x : f) x = 100 * normal(rng);
    Eigen::MatrixXd M_u, M_f;
    Eigen::VectorXd rhs;
    dynamics.dynamics_rows(M_u, M_f, rhs);
    const Eigen::VectorXd u = M_u.completeOrthogonalDecomposition().solve(rhs - M_f * f);
    ASSERT_LT((M_u * u + M_f * f - rhs).norm(), 1e-8 * (1 + rhs.norm()));

    Eigen::VectorXd tau0, vdot0;
    Eigen::MatrixXd Y_u, Y_f, Y_a;
    dynamics.torque_map(tau0, Y_u, Y_f);
    dynamics.acceleration_map(vdot0, Y_a);
    const Eigen::VectorXd tau = tau0 + Y_u * u + Y_f * f;      // eq. 8
    const Eigen::VectorXd vdot = vdot0 + Y_a * u;              // eq. 10

    Eigen::VectorXd generalized = dynamics.J_f().transpose() * f;
    generalized.tail(m.nv() - 6) += tau;
    const Eigen::VectorXd vdot_model = model::forward_dynamics(m, data, q, v, generalized);
    EXPECT_LT((vdot_model - vdot).norm(), 1e-8 * (1 + vdot.norm())) << "sample " << sample;
    // And the contact points do not accelerate (eq. 2).
    EXPECT_LT((dynamics.J_f() * vdot + dynamics.drift_f()).norm(), 1e-8 * (1 + vdot.norm()));
  }
}
