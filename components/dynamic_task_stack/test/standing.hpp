// HRP-2 standing in half-sitting with its soles on z = 0: the state the stack's tests start from.
#pragma once

#include <string>

#include "foothold/model/robot_description.hpp"
#include "foothold/model/robot_model.hpp"
#include "foothold/stack/walking_types.hpp"

namespace foothold::stack::test {

inline const std::string kRobot = std::string(FOOTHOLD_SOURCE_DIR) + "/sim/robots/hrp2/hrp2.urdf";

/// The stack's defaults with HRP-2's feet and waist, from its robot description.
inline WalkingStackParameters hrp2_parameters() {
  const model::RobotDescription robot =
      model::read_robot_description(std::string(FOOTHOLD_SOURCE_DIR) + "/sim/robots/hrp2/robot.xml");
  WalkingStackParameters parameters;
  parameters.take_robot(robot);
  return parameters;
}

struct Standing {
  model::RobotModel model = model::RobotModel::from_urdf_file(kRobot);
  Eigen::VectorXd q, v;
  Standing() {
    const std::string posture = std::string(FOOTHOLD_SOURCE_DIR) + "/sim/robots/hrp2/half_sitting.txt";
    q = model::posture_configuration(model, model::read_posture(posture), posture);
    model::RobotData data = model::make_data(model);
    model::forward_kinematics(model, data, q);
    const double ankle = model::frame_placement(data, model.frame_index("RLEG_LINK5")).translation.z();
    q[2] += 0.105 - ankle;
    v = Eigen::VectorXd::Zero(model.nv());
  }
};

}  // namespace foothold::stack::test
