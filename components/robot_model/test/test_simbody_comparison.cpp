// Cross-check against Simbody 3.7 built from the same RobotModel (foothold_simbody_model).
#include "foothold/model/simbody_model.hpp"
#include "test_support.hpp"

namespace foothold::model {
namespace {

constexpr int kSamples = 100;
constexpr double kRelTol = 1e-9;

double relativeError(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b) {
  return (a - b).norm() / std::max(1.0, b.norm());
}

class SimbodyComparison : public ::testing::TestWithParam<std::string> {};

TEST_P(SimbodyComparison, MassMatrixBiasCenterOfMassPosesAndJacobians) {
  if (GetParam() == "jvrc1" && test::jvrc1Path().empty()) GTEST_SKIP() << "jvrc1.urdf not found";
  const RobotModel model = test::loadNamed(GetParam());
  SimbodyRobot simbody(model);
  RobotData data = make_data(model);
  std::mt19937_64 rng(31);
  const int samples = kSamples;
  for (int s = 0; s < samples; ++s) {
    const Eigen::VectorXd q = random_configuration(model, rng);
    const Eigen::VectorXd v = random_velocity(model, rng, 1.5);
    const Eigen::VectorXd vdot = random_velocity(model, rng, 3.0);
    simbody.set_state(q, v);

    forward_kinematics(model, data, q, v);
    for (int i = 0; i < model.nbodies(); ++i) {
      const SE3 X = simbody.body_placement(i);
      ASSERT_LT((X.rotation - data.oMi[static_cast<std::size_t>(i)].rotation).norm(), 1e-12) << "body " << i;
      ASSERT_LT((X.translation - data.oMi[static_cast<std::size_t>(i)].translation).norm(), 1e-12) << "body " << i;
    }
    ASSERT_LT((simbody.center_of_mass() - center_of_mass(model, data)).norm(), 1e-12);
    // Frame Jacobians (world-aligned, about every frame's origin) of every frame.
    Eigen::MatrixXd J(6, model.nv());
    for (FrameIndex f = 0; f < model.nframes(); ++f) {
      const Frame& frame = model.frames()[static_cast<std::size_t>(f)];
      frame_jacobian(model, data, f, ReferenceFrame::LocalWorldAligned, J);
      ASSERT_LT(relativeError(J, simbody.frame_jacobian(frame.body, frame.placement.translation)), kRelTol)
          << "frame " << frame.name << ", sample " << s;
    }
    ASSERT_LT(relativeError(crba(model, data, q), simbody.mass_matrix()), kRelTol) << "sample " << s;
    ASSERT_LT(relativeError(nonlinear_effects(model, data, q, v), simbody.inverse_dynamics(Eigen::VectorXd::Zero(model.nv()))),
              kRelTol)
        << "sample " << s;
    ASSERT_LT(relativeError(rnea(model, data, q, v, vdot), simbody.inverse_dynamics(vdot)), kRelTol) << "sample " << s;
    // State read-back (the Simbody plant's path): same placement (quaternion up to sign), same v.
    const Eigen::VectorXd q_back = simbody.foothold_configuration();
    ASSERT_LT((base_placement(q_back).rotation - base_placement(q).rotation).norm(), 1e-12);
    ASSERT_LT((q_back.head<3>() - q.head<3>()).norm(), 1e-12);
    ASSERT_LT((q_back.tail(model.nj()) - q.tail(model.nj())).norm(), 1e-12);
    ASSERT_LT((simbody.foothold_velocity() - v).norm(), 1e-12);
  }
}

INSTANTIATE_TEST_SUITE_P(Models, SimbodyComparison, ::testing::Values("pendulum", "tree", "hrp2", "jvrc1"),
                         [](const auto& info) { return info.param; });

}  // namespace
}  // namespace foothold::model
