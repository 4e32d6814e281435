// HRP-2 standing in half-sitting with its soles on z = 0: the state the stack's tests start from.
#pragma once

#include <fstream>
#include <map>
#include <sstream>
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
  parameters.feet = {robot.feet[0], robot.feet[1]};
  parameters.waist = robot.waist;
  return parameters;
}

struct Standing {
  model::RobotModel model = model::RobotModel::from_urdf_file(kRobot);
  Eigen::VectorXd q, v;
  Standing() {
    q = model::neutral_configuration(model);
    std::ifstream in(std::string(FOOTHOLD_SOURCE_DIR) + "/sim/robots/hrp2/half_sitting.txt");
    std::map<std::string, double> posture;
    std::string line;
    while (std::getline(in, line)) {
      std::istringstream words(line.substr(0, line.find('#')));
      std::string name;
      double angle;
      if (words >> name >> angle) posture[name] = angle;
    }
    for (int j = 0; j < model.nj(); ++j) {
      const auto it = posture.find(model.joints()[static_cast<std::size_t>(j)].name);
      if (it != posture.end()) q[7 + j] = it->second;
    }
    model::RobotData data = model::make_data(model);
    model::forward_kinematics(model, data, q);
    const double ankle = model::frame_placement(data, model.frame_index("RLEG_LINK5")).translation.z();
    q[2] += 0.105 - ankle;
    v = Eigen::VectorXd::Zero(model.nv());
  }
};

}  // namespace foothold::stack::test
