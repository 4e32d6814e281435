// A robot as foothold's components see it: its URDF, plus what a URDF does not say and the
// controller needs: which links are the feet (right, then left) and the waist, the sole when
// the feet's collision boxes are not it, and the standing posture. The drives (joint damping,
// rotor inertia) are in the URDF itself (joint_drives, robot_model.hpp). Written once in a
// small file beside the URDF and read by the plant, the stack, the detector and the pattern generator, which take
// its values unless their own parameter is set:
//
//   <robot_description urdf="hrp2.urdf">        <!-- relative to this file -->
//     <feet right="RLEG_LINK5" left="LLEG_LINK5"/>
//     <waist link="BODY"/>
//     <sole centre="0.015 0.0125 -0.095" size="0.19 0.115 0.02"/>  <!-- optional, m -->
//     <posture file="half_sitting.txt"/>         <!-- optional: 'joint angle' per line -->
//   </robot_description>
//
// The sole is a box in the right foot's frame (the left one is its mirror in y); without it,
// each foot's URDF collision box is the sole (model::foot_sole). A URDF given where a
// description is expected is a description with only its URDF.
#pragma once

#include <map>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "foothold/model/sole.hpp"

namespace foothold::model {

struct RobotDescription {
  std::string file;                 ///< where it was read from
  std::string urdf;                 ///< the URDF (the file itself for a bare URDF)
  std::vector<std::string> feet;    ///< {} or {right, left}
  std::string waist;                ///< "" when not described
  std::vector<double> sole_box;     ///< {} or centre x y z, size x y z (m)
  std::string posture;              ///< posture file, "" when not described
};

/// Reads a description, or takes a URDF as one. Throws std::invalid_argument with
/// "file:line: what" on malformed XML, unknown elements or attributes, a missing URDF.
RobotDescription read_robot_description(const std::string& path);
/// The same for a component's `robot` parameter: `value` as written in the deployment (empty:
/// an error naming the parameter), `resolved` the path it names.
RobotDescription read_robot_parameter(const std::string& value, const std::string& resolved);

/// Joint angles of a posture file: one "joint_name angle_rad" per line, '#' comments. Throws
/// std::invalid_argument "file:line: what" (a missing angle, a non-finite one, a joint twice).
std::map<std::string, double> read_posture(const std::string& path);

class RobotModel;
/// The neutral configuration with the posture's joint angles (base at the origin, unrotated).
/// Throws std::invalid_argument naming `source` and a joint the model does not have.
Eigen::VectorXd posture_configuration(const RobotModel& model, const std::map<std::string, double>& posture,
                                      const std::string& source);

/// The robot standing in its described posture (neutral without one) with its base at the
/// origin, unrotated, and its lowest sole point on the plane z = 0: where the plant starts it
/// by default. What a walking pattern generator needs to start from it.
struct StandingStance {
  SoleBox sole;                                             ///< the right foot's (model::foot_sole)
  Eigen::Vector3d right_foot = Eigen::Vector3d::Zero();    ///< x, y (m), yaw (rad) of the right foot frame
  double feet_distance = 0.0;  ///< m, the left foot frame's y in the right one's
  double com_height = 0.0;     ///< m, the CoM above the lowest sole point
};
/// Throws std::invalid_argument naming the file, the link or the joint (no feet described, a
/// posture joint the URDF does not have, a sole that is not a box).
StandingStance standing_stance(const RobotDescription& robot);

/// The component's `feet` parameter (link names separated by spaces) if it is set, else the
/// description's; throws naming the parameter and the file when neither gives them.
std::vector<std::string> described_feet(const RobotDescription& robot, const std::string& feet_parameter);
/// The `waist` parameter if set, else the description's (throws likewise).
std::string described_waist(const RobotDescription& robot, const std::string& waist_parameter);
/// The `sole_box` parameter if set, else the description's (may be empty: the URDF's boxes).
std::vector<double> described_sole(const RobotDescription& robot, const std::vector<double>& sole_parameter);
/// The `posture` parameter's resolved path if set (non-empty), else the description's (may be
/// empty).
std::string described_posture(const RobotDescription& robot, const std::string& resolved_parameter);

}  // namespace foothold::model
