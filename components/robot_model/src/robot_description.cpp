#include "foothold/model/robot_description.hpp"

#include <tinyxml2.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <stdexcept>

#include "foothold/model/robot_model.hpp"

namespace foothold::model {
namespace {

[[noreturn]] void fail(const std::string& file, int line, const std::string& what) {
  throw std::invalid_argument(file + ":" + std::to_string(line) + ": " + what);
}

void only_attributes(const std::string& file, const tinyxml2::XMLElement& element,
                     const std::set<std::string>& allowed) {
  for (const auto* a = element.FirstAttribute(); a; a = a->Next())
    if (!allowed.count(a->Name()))
      fail(file, element.GetLineNum(), "<" + std::string(element.Name()) + ">: unknown attribute '" + a->Name() + "'");
}

std::string required(const std::string& file, const tinyxml2::XMLElement& element, const char* name) {
  const char* value = element.Attribute(name);
  if (!value || !*value)
    fail(file, element.GetLineNum(), "<" + std::string(element.Name()) + "> needs attribute '" + name + "'");
  return value;
}

std::vector<double> three_numbers(const std::string& file, const tinyxml2::XMLElement& element, const char* name) {
  std::istringstream in(required(file, element, name));
  std::vector<double> values;
  for (double v; in >> v;) values.push_back(v);
  if (values.size() != 3 || !in.eof())
    fail(file, element.GetLineNum(), "<sole> " + std::string(name) + ": expected three numbers (m)");
  return values;
}

}  // namespace

RobotDescription read_robot_description(const std::string& path) {
  tinyxml2::XMLDocument document;
  if (document.LoadFile(path.c_str()) != tinyxml2::XML_SUCCESS)
    fail(path, document.ErrorLineNum(), std::string("cannot read the robot: ") + document.ErrorStr());
  const tinyxml2::XMLElement* root = document.RootElement();
  RobotDescription robot;
  robot.file = path;
  if (std::string(root->Name()) == "robot") {   // a bare URDF
    robot.urdf = path;
    return robot;
  }
  if (std::string(root->Name()) != "robot_description")
    fail(path, root->GetLineNum(), "the root element is <" + std::string(root->Name()) +
                                       ">; expected <robot_description> (or a URDF's <robot>)");
  only_attributes(path, *root, {"urdf"});
  const std::filesystem::path folder = std::filesystem::path(path).parent_path();
  robot.urdf = (folder / required(path, *root, "urdf")).lexically_normal().string();
  if (!std::filesystem::exists(robot.urdf))
    fail(path, root->GetLineNum(), "urdf '" + robot.urdf + "' does not exist");
  std::set<std::string> seen;
  for (const auto* child = root->FirstChildElement(); child; child = child->NextSiblingElement()) {
    const std::string name = child->Name();
    if (!seen.insert(name).second) fail(path, child->GetLineNum(), "<" + name + "> is given twice");
    if (name == "feet") {
      only_attributes(path, *child, {"right", "left"});
      robot.feet = {required(path, *child, "right"), required(path, *child, "left")};
    } else if (name == "waist") {
      only_attributes(path, *child, {"link"});
      robot.waist = required(path, *child, "link");
    } else if (name == "sole") {
      only_attributes(path, *child, {"centre", "size"});
      robot.sole_box = three_numbers(path, *child, "centre");
      for (double v : three_numbers(path, *child, "size")) {
        if (!(v > 0.0)) fail(path, child->GetLineNum(), "<sole> size: expected positive numbers (m)");
        robot.sole_box.push_back(v);
      }
    } else if (name == "posture") {
      only_attributes(path, *child, {"file"});
      robot.posture = (folder / required(path, *child, "file")).lexically_normal().string();
      if (!std::filesystem::exists(robot.posture))
        fail(path, child->GetLineNum(), "posture file '" + robot.posture + "' does not exist");
    } else {
      fail(path, child->GetLineNum(), "unknown element <" + name + ">; expected feet, waist, sole or posture");
    }
  }
  return robot;
}

std::vector<std::string> described_feet(const RobotDescription& robot, const std::string& feet_parameter) {
  std::istringstream words(feet_parameter);
  std::vector<std::string> names;
  for (std::string name; words >> name;) names.push_back(name);
  if (!names.empty()) return names;
  if (robot.feet.empty())
    throw std::invalid_argument("parameter 'feet' is empty and " + robot.file +
                                " names no feet: give the right and left foot links, or a robot description "
                                "with <feet right=... left=...>");
  return robot.feet;
}

std::string described_waist(const RobotDescription& robot, const std::string& waist_parameter) {
  if (!waist_parameter.empty()) return waist_parameter;
  if (robot.waist.empty())
    throw std::invalid_argument("parameter 'waist' is empty and " + robot.file +
                                " names no waist: give the waist link, or a robot description with <waist link=...>");
  return robot.waist;
}

std::vector<double> described_sole(const RobotDescription& robot, const std::vector<double>& sole_parameter) {
  return sole_parameter.empty() ? robot.sole_box : sole_parameter;
}

std::string described_posture(const RobotDescription& robot, const std::string& resolved_parameter) {
  return resolved_parameter.empty() ? robot.posture : resolved_parameter;
}

RobotDescription read_robot_parameter(const std::string& value, const std::string& resolved) {
  if (value.empty())
    throw std::invalid_argument("parameter 'robot' is required: a robot description or a URDF");
  return read_robot_description(resolved);
}

std::map<std::string, double> read_posture(const std::string& path) {
  std::ifstream in(path);
  if (!in) fail(path, 0, "cannot open the posture file");
  std::map<std::string, double> posture;
  std::string line;
  for (int number = 1; std::getline(in, line); ++number) {
    line = line.substr(0, line.find('#'));
    std::istringstream words(line);
    std::string joint, angle_text, extra;
    if (!(words >> joint)) continue;
    if (!(words >> angle_text) || (words >> extra))
      fail(path, number, "expected \"joint_name angle_rad\", got \"" + line + "\"");
    char* end = nullptr;
    const double angle = std::strtod(angle_text.c_str(), &end);
    if (*end != '\0' || !std::isfinite(angle))
      fail(path, number, "angle \"" + angle_text + "\" of joint '" + joint + "' is not a finite number");
    if (!posture.emplace(joint, angle).second) fail(path, number, "joint '" + joint + "' is listed twice");
  }
  return posture;
}

Eigen::VectorXd posture_configuration(const RobotModel& model, const std::map<std::string, double>& posture,
                                      const std::string& source) {
  Eigen::VectorXd q = neutral_configuration(model);
  const auto& names = model.joint_names();
  for (const auto& [joint, angle] : posture) {
    if (std::find(names.begin(), names.end(), joint) == names.end())
      throw std::invalid_argument(source + ": joint '" + joint + "' is not a joint of the robot model '" +
                                  model.name() + "'");
    q[model.joints()[static_cast<std::size_t>(model.joint_index(joint))].idx_q] = angle;
  }
  return q;
}

StandingStance standing_stance(const RobotDescription& robot) {
  const std::vector<std::string> feet = described_feet(robot, "");
  const RobotModel model = RobotModel::from_urdf_file(robot.urdf);
  const Eigen::VectorXd q = robot.posture.empty() ? neutral_configuration(model)
                                                  : posture_configuration(model, read_posture(robot.posture), robot.posture);
  RobotData data = make_data(model);
  forward_kinematics(model, data, q);
  StandingStance stance;
  stance.sole = foot_sole(robot.urdf, feet, robot.sole_box);
  const SE3& right = frame_placement(data, model.frame_index(feet[0]));
  const SE3& left = frame_placement(data, model.frame_index(feet[1]));
  const auto sole_bottom = [&](const SE3& foot, const SoleBox& sole) {
    double lowest = INFINITY;   // the lowest corner of the sole's bottom face
    for (const Eigen::Vector2d& c : sole.corners())
      lowest = std::min(lowest, (foot.rotation * Eigen::Vector3d(c.x(), c.y(), sole.height()) + foot.translation).z());
    return lowest;
  };
  const double ground = std::min(sole_bottom(right, stance.sole), sole_bottom(left, stance.sole.mirrored()));
  const double yaw = std::atan2(right.rotation(1, 0), right.rotation(0, 0));
  stance.right_foot = Eigen::Vector3d(right.translation.x(), right.translation.y(), yaw);
  stance.feet_distance =
      (Eigen::Vector2d(-std::sin(yaw), std::cos(yaw))).dot((left.translation - right.translation).head<2>());
  stance.com_height = center_of_mass(model, data).z() - ground;
  return stance;
}

}  // namespace foothold::model
