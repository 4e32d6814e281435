// Shared helpers of the algorithm translation units (not installed).
#pragma once

#include <cassert>
#include <stdexcept>
#include <string>

#include "foothold/model/robot_model.hpp"

namespace foothold::model::internal {

/// API boundary size check; builds the message only on failure.
inline void checkSize(Eigen::Index actual, Eigen::Index expected, const char* what, const char* where) {
  if (actual != expected) {
    throw std::invalid_argument(std::string(where) + ": " + what + " has size " + std::to_string(actual) +
                                ", expected " + std::to_string(expected));
  }
}

inline void checkFrame(const RobotModel& model, FrameIndex frame, const char* where) {
  if (frame < 0 || frame >= model.nframes()) {
    throw std::out_of_range(std::string(where) + ": frame index " + std::to_string(frame) + " out of range [0, " +
                            std::to_string(model.nframes()) + ")");
  }
}

inline bool isRevolute(const Body& body) { return body.joint_type != JointType::Prismatic; }

/// Joint motion subspace column times a scalar, body frame.
inline Motion jointMotion(const Body& body, double qdot) {
  return isRevolute(body) ? Motion(Eigen::Vector3d::Zero(), body.axis * qdot)
                          : Motion(body.axis * qdot, Eigen::Vector3d::Zero());
}
/// S^T f.
inline double jointProject(const Body& body, const Force& f) {
  return isRevolute(body) ? body.axis.dot(f.angular) : body.axis.dot(f.linear);
}

/// Placement of body i (i >= 1) in its parent for joint position qj.
inline SE3 jointPlacement(const Body& body, double qj) {
  if (isRevolute(body)) {
    return {body.joint_placement.rotation * axis_angle_rotation(body.axis, qj), body.joint_placement.translation};
  }
  return {body.joint_placement.rotation, body.joint_placement.translation + body.joint_placement.rotation * (body.axis * qj)};
}

/// Fills data.liMi for all moving bodies and returns the base placement.
inline void computeJointPlacements(const RobotModel& model, RobotData& data, const Eigen::Ref<const Eigen::VectorXd>& q) {
  const auto& bodies = model.bodies();
  data.liMi[0] = base_placement(q);
  for (std::size_t i = 1; i < bodies.size(); ++i) {
    data.liMi[i] = jointPlacement(bodies[i], q[7 + bodies[i].joint]);
  }
}

}  // namespace foothold::model::internal
