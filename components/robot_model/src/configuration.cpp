// Configuration-space helpers: neutral/random configurations, Lie-group integrate/difference.
#include <cmath>

#include "foothold/model/robot_model.hpp"
#include "internal.hpp"

namespace foothold::model {

namespace {

constexpr double kPi = 3.14159265358979323846;

/// Uniform in [0, 1) from the raw 64-bit generator output (portable, unlike std distributions).
double uniform01(std::mt19937_64& rng) { return static_cast<double>(rng() >> 11) * 0x1.0p-53; }

Eigen::Quaterniond quaternionFromQ(const Eigen::Ref<const Eigen::VectorXd>& q) {
  return Eigen::Quaterniond(q[6], q[3], q[4], q[5]);  // stored (x, y, z, w)
}

void writeQuaternion(const Eigen::Quaterniond& quat, Eigen::Ref<Eigen::VectorXd> q) {
  q[3] = quat.x();
  q[4] = quat.y();
  q[5] = quat.z();
  q[6] = quat.w();
}

/// V(w) of the SE(3) exponential: translation = V(w) * v.
Eigen::Matrix3d leftJacobianSO3(const Eigen::Vector3d& w) {
  const double theta2 = w.squaredNorm();
  const double theta = std::sqrt(theta2);
  double c1, c2;  // (1 - cos)/theta^2, (theta - sin)/theta^3
  if (theta < 1e-4) {
    c1 = 0.5 - theta2 / 24.0;
    c2 = 1.0 / 6.0 - theta2 / 120.0;
  } else {
    c1 = (1.0 - std::cos(theta)) / theta2;
    c2 = (theta - std::sin(theta)) / (theta2 * theta);
  }
  const Eigen::Matrix3d W = skew(w);
  return Eigen::Matrix3d::Identity() + c1 * W + c2 * W * W;
}

Eigen::Matrix3d leftJacobianSO3Inverse(const Eigen::Vector3d& w) {
  const double theta2 = w.squaredNorm();
  const double theta = std::sqrt(theta2);
  double c;
  if (theta < 1e-4) {
    c = 1.0 / 12.0 + theta2 / 720.0;
  } else {
    c = (1.0 - theta * std::sin(theta) / (2.0 * (1.0 - std::cos(theta)))) / theta2;
  }
  const Eigen::Matrix3d W = skew(w);
  return Eigen::Matrix3d::Identity() - 0.5 * W + c * W * W;
}

}  // namespace

SE3 base_placement(const Eigen::Ref<const Eigen::VectorXd>& q) {
  return {quaternionFromQ(q).normalized().toRotationMatrix(), q.head<3>()};
}

Eigen::VectorXd neutral_configuration(const RobotModel& model) {
  Eigen::VectorXd q = Eigen::VectorXd::Zero(model.nq());
  q[6] = 1.0;
  for (const auto& joint : model.joints()) {
    if (joint.lower_position > 0.0 || joint.upper_position < 0.0) {
      q[joint.idx_q] = 0.5 * (joint.lower_position + joint.upper_position);
    }
  }
  return q;
}

Eigen::VectorXd random_configuration(const RobotModel& model, std::mt19937_64& rng) {
  Eigen::VectorXd q(model.nq());
  for (int k = 0; k < 3; ++k) q[k] = 2.0 * uniform01(rng) - 1.0;
  // Shoemake's uniform random rotation.
  const double u1 = uniform01(rng), u2 = uniform01(rng), u3 = uniform01(rng);
  const double s1 = std::sqrt(1.0 - u1), s2 = std::sqrt(u1);
  q[3] = s1 * std::sin(2.0 * kPi * u2);
  q[4] = s1 * std::cos(2.0 * kPi * u2);
  q[5] = s2 * std::sin(2.0 * kPi * u3);
  q[6] = s2 * std::cos(2.0 * kPi * u3);
  for (const auto& joint : model.joints()) {
    const bool bounded = std::isfinite(joint.lower_position) && std::isfinite(joint.upper_position);
    const double lo = bounded ? joint.lower_position : -kPi;
    const double hi = bounded ? joint.upper_position : kPi;
    q[joint.idx_q] = lo + (hi - lo) * uniform01(rng);
  }
  return q;
}

Eigen::VectorXd random_velocity(const RobotModel& model, std::mt19937_64& rng, double scale) {
  Eigen::VectorXd v(model.nv());
  for (Eigen::Index k = 0; k < v.size(); ++k) v[k] = scale * (2.0 * uniform01(rng) - 1.0);
  return v;
}

void integrate(const RobotModel& model, const Eigen::Ref<const Eigen::VectorXd>& q,
               const Eigen::Ref<const Eigen::VectorXd>& v, double dt, Eigen::Ref<Eigen::VectorXd> q_out) {
  internal::checkSize(q.size(), model.nq(), "q", "integrate");
  internal::checkSize(v.size(), model.nv(), "v", "integrate");
  internal::checkSize(q_out.size(), model.nq(), "q_out", "integrate");
  const Eigen::Quaterniond quat = quaternionFromQ(q).normalized();
  const Eigen::Vector3d lin = v.head<3>() * dt;
  const Eigen::Vector3d ang = v.segment<3>(3) * dt;
  // Quaternion exponential of the body rotation increment.
  const double theta = ang.norm();
  const double half = 0.5 * theta;
  const double sinc_half = theta < 1e-8 ? 0.5 - theta * theta / 48.0 : std::sin(half) / theta;  // sin(t/2)/t
  const Eigen::Quaterniond dquat(std::cos(half), sinc_half * ang.x(), sinc_half * ang.y(), sinc_half * ang.z());
  const Eigen::Vector3d position = q.head<3>() + quat.toRotationMatrix() * (leftJacobianSO3(ang) * lin);
  const Eigen::Quaterniond new_quat = (quat * dquat).normalized();
  q_out.head<3>() = position;
  writeQuaternion(new_quat, q_out);
  for (int j = 0; j < model.nj(); ++j) q_out[7 + j] = q[7 + j] + v[6 + j] * dt;
}

Eigen::VectorXd integrate(const RobotModel& model, const Eigen::Ref<const Eigen::VectorXd>& q,
                          const Eigen::Ref<const Eigen::VectorXd>& v, double dt) {
  Eigen::VectorXd out(model.nq());
  integrate(model, q, v, dt, out);
  return out;
}

Eigen::VectorXd difference(const RobotModel& model, const Eigen::Ref<const Eigen::VectorXd>& q0,
                           const Eigen::Ref<const Eigen::VectorXd>& q1) {
  internal::checkSize(q0.size(), model.nq(), "q0", "difference");
  internal::checkSize(q1.size(), model.nq(), "q1", "difference");
  const Eigen::Quaterniond quat0 = quaternionFromQ(q0).normalized();
  const Eigen::Quaterniond quat1 = quaternionFromQ(q1).normalized();
  Eigen::Quaterniond dquat = quat0.conjugate() * quat1;
  if (dquat.w() < 0.0) dquat.coeffs() = -dquat.coeffs();  // shortest rotation
  const Eigen::Vector3d xyz = dquat.vec();
  const double s = xyz.norm();
  const double theta = 2.0 * std::atan2(s, dquat.w());
  const Eigen::Vector3d ang = s < 1e-12 ? Eigen::Vector3d(2.0 * xyz / dquat.w()) : Eigen::Vector3d(theta / s * xyz);
  const Eigen::Vector3d p_rel = quat0.toRotationMatrix().transpose() * (q1.head<3>() - q0.head<3>());
  Eigen::VectorXd v(model.nv());
  v.head<3>() = leftJacobianSO3Inverse(ang) * p_rel;
  v.segment<3>(3) = ang;
  v.tail(model.nj()) = q1.tail(model.nj()) - q0.tail(model.nj());
  for (const auto& joint : model.joints()) {
    // Continuous joints are angles on the circle: take the shortest way round.
    if (joint.type == JointType::Continuous) v[joint.idx_v] = std::remainder(v[joint.idx_v], 2.0 * kPi);
  }
  return v;
}

}  // namespace foothold::model
