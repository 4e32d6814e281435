// Kinematics vs finite differences of the kinematics along q(t) = integrate(q, v t) (vdot = 0).
#include <cmath>

#include "test_support.hpp"

namespace foothold::model {
namespace {

constexpr int kSamples = 100;
constexpr double kStep = 1e-7;
constexpr double kTol = 1e-5;

Eigen::Vector3d rotationLog(const Eigen::Matrix3d& R) {
  const Eigen::AngleAxisd aa(R);
  return aa.angle() * aa.axis();
}

class Kinematics : public ::testing::TestWithParam<std::string> {
 protected:
  void SetUp() override {
    if (GetParam() == "jvrc1" && test::jvrc1Path().empty()) GTEST_SKIP() << "jvrc1.urdf not found";
    model_ = std::make_unique<RobotModel>(test::loadNamed(GetParam()));
  }
  std::unique_ptr<RobotModel> model_;
};

TEST_P(Kinematics, IntegrateDifferenceRoundTrip) {
  const RobotModel& model = *model_;
  std::mt19937_64 rng(7);
  for (int s = 0; s < kSamples; ++s) {
    const Eigen::VectorXd q0 = random_configuration(model, rng);
    const Eigen::VectorXd v = random_velocity(model, rng, 1.0);
    const Eigen::VectorXd q1 = integrate(model, q0, v, 1.0);
    EXPECT_NEAR(q1.segment<4>(3).norm(), 1.0, 1e-14);
    EXPECT_LT((difference(model, q0, q1) - v).norm(), 1e-10);
    // In place (aliasing q_out == q) gives the same.
    Eigen::VectorXd q_alias = q0;
    integrate(model, q_alias, v, 1.0, q_alias);
    EXPECT_LT((q_alias - q1).norm(), 1e-15);
  }
  const Eigen::VectorXd q = neutral_configuration(model);
  EXPECT_DOUBLE_EQ(q[6], 1.0);
  for (const auto& joint : model.joints()) {
    if (joint.type != JointType::Continuous) continue;
    // Continuous joints: difference takes the short way round the circle.
    Eigen::VectorXd q1 = q;
    q1[joint.idx_q] = q[joint.idx_q] + 2.0 * 3.14159265358979323846 + 0.25;
    EXPECT_NEAR(difference(model, q, q1)[joint.idx_v], 0.25, 1e-12);
  }
  EXPECT_THROW(integrate(model, q.head(model.nq() - 1), Eigen::VectorXd::Zero(model.nv()), 1.0), std::invalid_argument);
}

TEST_P(Kinematics, RandomConfigurationsRespectLimitsAndSeed) {
  const RobotModel& model = *model_;
  std::mt19937_64 a(42), b(42);
  for (int s = 0; s < kSamples; ++s) {
    const Eigen::VectorXd q = random_configuration(model, a);
    EXPECT_EQ(q, random_configuration(model, b));
    for (const auto& joint : model.joints()) {
      if (std::isfinite(joint.lower_position)) {
        EXPECT_GE(q[joint.idx_q], joint.lower_position);
        EXPECT_LE(q[joint.idx_q], joint.upper_position);
      }
    }
  }
}

TEST_P(Kinematics, FrameJacobiansMatchFiniteDifferences) {
  const RobotModel& model = *model_;
  RobotData data = make_data(model), plus = make_data(model), minus = make_data(model);
  Eigen::MatrixXd J(6, model.nv()), J_local(6, model.nv());
  std::mt19937_64 rng(11);
  for (int s = 0; s < kSamples; ++s) {
    const Eigen::VectorXd q = random_configuration(model, rng);
    const Eigen::VectorXd v = random_velocity(model, rng, 2.0);
    forward_kinematics(model, data, q, v);
    forward_kinematics(model, plus, integrate(model, q, v, kStep));
    forward_kinematics(model, minus, integrate(model, q, v, -kStep));
    for (FrameIndex f = 0; f < model.nframes(); ++f) {
      frame_jacobian(model, data, f, ReferenceFrame::LocalWorldAligned, J);
      frame_jacobian(model, data, f, ReferenceFrame::Local, J_local);
      const Eigen::Vector3d lin_fd = (plus.oMf[f].translation - minus.oMf[f].translation) / (2 * kStep);
      const Eigen::Vector3d ang_fd = rotationLog(plus.oMf[f].rotation * minus.oMf[f].rotation.transpose()) / (2 * kStep);
      const Vector6d Jv = J * v;
      ASSERT_LT((Jv.head<3>() - lin_fd).norm(), kTol) << model.frames()[f].name << " sample " << s;
      ASSERT_LT((Jv.tail<3>() - ang_fd).norm(), kTol) << model.frames()[f].name << " sample " << s;
      const Eigen::Matrix3d& R = data.oMf[f].rotation;
      const Vector6d Jv_local = J_local * v;
      ASSERT_LT((Jv_local.head<3>() - R.transpose() * Jv.head<3>()).norm(), 1e-12);
      ASSERT_LT((Jv_local.tail<3>() - R.transpose() * Jv.tail<3>()).norm(), 1e-12);
      // frame_velocity agrees with J v in both conventions.
      ASSERT_LT((frame_velocity(model, data, f, ReferenceFrame::LocalWorldAligned).to_vector() - Jv).norm(), 1e-12);
      ASSERT_LT((frame_velocity(model, data, f, ReferenceFrame::Local).to_vector() - Jv_local).norm(), 1e-12);
    }
  }
}

TEST_P(Kinematics, FrameDriftsMatchFiniteDifferences) {
  const RobotModel& model = *model_;
  RobotData data = make_data(model), plus = make_data(model), minus = make_data(model);
  Eigen::MatrixXd Jp(6, model.nv()), Jm(6, model.nv());
  std::mt19937_64 rng(13);
  for (int s = 0; s < kSamples; ++s) {
    const Eigen::VectorXd q = random_configuration(model, rng);
    const Eigen::VectorXd v = random_velocity(model, rng, 2.0);
    forward_kinematics(model, data, q, v);
    forward_kinematics(model, plus, integrate(model, q, v, kStep));
    forward_kinematics(model, minus, integrate(model, q, v, -kStep));
    for (FrameIndex f = 0; f < model.nframes(); ++f) {
      for (ReferenceFrame rf : {ReferenceFrame::LocalWorldAligned, ReferenceFrame::Local}) {
        frame_jacobian(model, plus, f, rf, Jp);
        frame_jacobian(model, minus, f, rf, Jm);
        const Vector6d fd = (Jp * v - Jm * v) / (2 * kStep);  // d/dt (J v) at vdot = 0
        ASSERT_LT((frame_drift(model, data, f, rf) - fd).norm(), kTol)
            << model.frames()[f].name << " sample " << s << (rf == ReferenceFrame::Local ? " local" : " lwa");
      }
    }
  }
}

TEST_P(Kinematics, DriftIsSecondDerivativeOfWorldPosition) {
  // Independent of Jacobians: the LOCAL_WORLD_ALIGNED drift is the classical acceleration.
  const RobotModel& model = *model_;
  RobotData data = make_data(model), plus = make_data(model), minus = make_data(model);
  const double h = 1e-4;
  std::mt19937_64 rng(17);
  for (int s = 0; s < kSamples; ++s) {
    const Eigen::VectorXd q = random_configuration(model, rng);
    const Eigen::VectorXd v = random_velocity(model, rng, 2.0);
    forward_kinematics(model, data, q, v);
    forward_kinematics(model, plus, integrate(model, q, v, h));
    forward_kinematics(model, minus, integrate(model, q, v, -h));
    for (FrameIndex f = 0; f < model.nframes(); ++f) {
      const Eigen::Vector3d acc_fd =
          (plus.oMf[f].translation - 2.0 * data.oMf[f].translation + minus.oMf[f].translation) / (h * h);
      ASSERT_LT((frame_drift(model, data, f, ReferenceFrame::LocalWorldAligned).head<3>() - acc_fd).norm(), 1e-4)
          << model.frames()[f].name;
    }
  }
}

TEST_P(Kinematics, PointJacobianAndDriftMatchFiniteDifferences) {
  const RobotModel& model = *model_;
  RobotData data = make_data(model), plus = make_data(model), minus = make_data(model);
  Eigen::MatrixXd J(3, model.nv()), Jp(3, model.nv()), Jm(3, model.nv());
  std::mt19937_64 rng(19);
  for (int s = 0; s < kSamples; ++s) {
    const Eigen::VectorXd q = random_configuration(model, rng);
    const Eigen::VectorXd v = random_velocity(model, rng, 2.0);
    const Eigen::Vector3d p_local = 0.2 * random_velocity(model, rng).head<3>();
    const FrameIndex f = static_cast<FrameIndex>(rng() % static_cast<std::uint64_t>(model.nframes()));
    forward_kinematics(model, data, q, v);
    forward_kinematics(model, plus, integrate(model, q, v, kStep));
    forward_kinematics(model, minus, integrate(model, q, v, -kStep));
    point_jacobian(model, data, f, p_local, J);
    point_jacobian(model, plus, f, p_local, Jp);
    point_jacobian(model, minus, f, p_local, Jm);
    const Eigen::Vector3d vel_fd = (plus.oMf[f].act(p_local) - minus.oMf[f].act(p_local)) / (2 * kStep);
    ASSERT_LT((J * v - vel_fd).norm(), kTol);
    ASSERT_LT((point_drift(model, data, f, p_local) - (Jp * v - Jm * v) / (2 * kStep)).norm(), kTol);
  }
}

TEST_P(Kinematics, CenterOfMassJacobianAndDriftMatchFiniteDifferences) {
  const RobotModel& model = *model_;
  RobotData data = make_data(model), plus = make_data(model), minus = make_data(model);
  std::mt19937_64 rng(23);
  for (int s = 0; s < kSamples; ++s) {
    const Eigen::VectorXd q = random_configuration(model, rng);
    const Eigen::VectorXd v = random_velocity(model, rng, 2.0);
    forward_kinematics(model, data, q, v);
    forward_kinematics(model, plus, integrate(model, q, v, kStep));
    forward_kinematics(model, minus, integrate(model, q, v, -kStep));
    const Eigen::Vector3d com = center_of_mass(model, data);
    const Eigen::MatrixXd Jcom = com_jacobian(model, data);
    ASSERT_LT((data.com - com).norm(), 1e-13);  // com_jacobian's subtree CoM agrees
    const Eigen::Vector3d drift = com_drift(model, data);
    const Eigen::Vector3d com_fd = (center_of_mass(model, plus) - center_of_mass(model, minus)) / (2 * kStep);
    ASSERT_LT((Jcom * v - com_fd).norm(), kTol);
    const Eigen::Vector3d drift_fd = (com_jacobian(model, plus) * v - com_jacobian(model, minus) * v) / (2 * kStep);
    ASSERT_LT((drift - drift_fd).norm(), kTol);
  }
}

TEST_P(Kinematics, SizeAndIndexChecks) {
  const RobotModel& model = *model_;
  RobotData data = make_data(model);
  const Eigen::VectorXd q = neutral_configuration(model);
  Eigen::MatrixXd J(6, model.nv() + 1);
  forward_kinematics(model, data, q);
  EXPECT_THROW(frame_jacobian(model, data, 0, ReferenceFrame::Local, J), std::invalid_argument);
  EXPECT_THROW(frame_drift(model, data, 0, ReferenceFrame::Local), std::logic_error);  // no velocity pass yet
  EXPECT_THROW(frame_velocity(model, data, model.nframes(), ReferenceFrame::Local), std::out_of_range);
  EXPECT_THROW(forward_kinematics(model, data, q, Eigen::VectorXd::Zero(model.nv() - 1)), std::invalid_argument);
}

INSTANTIATE_TEST_SUITE_P(Models, Kinematics, ::testing::Values("pendulum", "tree", "hrp2", "jvrc1"),
                         [](const auto& info) { return info.param; });

}  // namespace
}  // namespace foothold::model
