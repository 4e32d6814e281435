// Reflected rotor inertia (armature) of geared actuators, shared by the plant and the
// controllers so that both see the same inertia matrix.
#include <tinyxml2.h>

#include <cmath>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "foothold/model/robot_model.hpp"

namespace foothold::model {

namespace {

Eigen::Vector3d parse_vector(const char* text, const Eigen::Vector3d& fallback) {
  if (!text) return fallback;
  Eigen::Vector3d v;
  std::istringstream in(text);
  in >> v.x() >> v.y() >> v.z();
  return in ? v : fallback;
}

}  // namespace

std::vector<double> per_joint_values(const std::vector<double>& values, std::size_t joints, const char* name) {
  if (values.size() == 1) return std::vector<double>(joints, values[0]);
  if (values.size() == joints) return values;
  throw std::invalid_argument(std::string(name) + " has " + std::to_string(values.size()) +
                              " values; expected 1 or " + std::to_string(joints) + " (one per joint)");
}

RobotModel load_with_rotor_inertia(const std::string& urdf_path, const std::vector<double>& rotor_inertia) {
  RobotModel plain = RobotModel::from_urdf_file(urdf_path);
  const std::vector<double> rotor = per_joint_values(rotor_inertia, plain.joints().size(), "rotor_inertia");
  bool any = false;
  for (double i : rotor) {
    if (!(i >= 0.0) || !std::isfinite(i))
      throw std::invalid_argument(urdf_path + ": rotor_inertia values must be finite and >= 0");
    any = any || i > 0.0;
  }
  if (!any) return plain;
  std::ifstream in(urdf_path);
  std::ostringstream text;
  text << in.rdbuf();
  const std::string xml = text.str();
  tinyxml2::XMLDocument document;
  if (document.Parse(xml.c_str(), xml.size()) != tinyxml2::XML_SUCCESS)
    throw std::invalid_argument(urdf_path + ": " + document.ErrorStr());
  tinyxml2::XMLElement* robot = document.RootElement();
  auto find = [robot](const char* kind, const std::string& name) {
    for (auto* e = robot->FirstChildElement(kind); e; e = e->NextSiblingElement(kind))
      if (e->Attribute("name") && name == e->Attribute("name")) return e;
    return static_cast<tinyxml2::XMLElement*>(nullptr);
  };
  for (std::size_t j = 0; j < rotor.size(); ++j) {
    if (rotor[j] <= 0.0) continue;
    const std::string& name = plain.joints()[j].name;
    tinyxml2::XMLElement* joint = find("joint", name);
    tinyxml2::XMLElement* child = joint ? joint->FirstChildElement("child") : nullptr;
    tinyxml2::XMLElement* link = child && child->Attribute("link") ? find("link", child->Attribute("link")) : nullptr;
    tinyxml2::XMLElement* inertial = link ? link->FirstChildElement("inertial") : nullptr;
    tinyxml2::XMLElement* inertia = inertial ? inertial->FirstChildElement("inertia") : nullptr;
    if (!inertia)
      throw std::invalid_argument(urdf_path + ": rotor inertia of joint '" + name +
                                  "' needs an <inertial><inertia> on its child link");
    const tinyxml2::XMLElement* axis_element = joint->FirstChildElement("axis");
    const Eigen::Vector3d axis =
        parse_vector(axis_element ? axis_element->Attribute("xyz") : nullptr, Eigen::Vector3d::UnitX()).normalized();
    const tinyxml2::XMLElement* origin = inertial->FirstChildElement("origin");
    const Eigen::Vector3d rpy = parse_vector(origin ? origin->Attribute("rpy") : nullptr, Eigen::Vector3d::Zero());
    const Eigen::Matrix3d R = (Eigen::AngleAxisd(rpy.z(), Eigen::Vector3d::UnitZ()) *
                               Eigen::AngleAxisd(rpy.y(), Eigen::Vector3d::UnitY()) *
                               Eigen::AngleAxisd(rpy.x(), Eigen::Vector3d::UnitX())).toRotationMatrix();
    // Disk: I along the axis, I/2 across (positive definite, triangle inequality holds).
    const Eigen::Matrix3d disk_link = rotor[j] / 2 * (Eigen::Matrix3d::Identity() + axis * axis.transpose());
    const Eigen::Matrix3d disk = R.transpose() * disk_link * R;   // in the inertial frame
    const char* names[3][3] = {{"ixx", "ixy", "ixz"}, {"ixy", "iyy", "iyz"}, {"ixz", "iyz", "izz"}};
    for (int r = 0; r < 3; ++r)
      for (int c = r; c < 3; ++c)
        inertia->SetAttribute(names[r][c], inertia->DoubleAttribute(names[r][c], 0.0) + disk(r, c));
  }
  tinyxml2::XMLPrinter printer;
  document.Print(&printer);
  return RobotModel::from_urdf_string(printer.CStr(), urdf_path);
}

JointDrives joint_drives_from_urdf(const std::string& urdf_path) {
  const RobotModel model = RobotModel::from_urdf_file(urdf_path);   // names and order
  const std::size_t n = model.joints().size();
  JointDrives drives{std::vector<double>(n, 0.0), std::vector<double>(n, 0.0)};
  tinyxml2::XMLDocument document;
  if (document.LoadFile(urdf_path.c_str()) != tinyxml2::XML_SUCCESS)
    throw std::invalid_argument(urdf_path + ": " + document.ErrorStr());
  const tinyxml2::XMLElement* robot = document.RootElement();
  const auto index_of = [&](const char* name) -> std::size_t {
    for (std::size_t j = 0; j < n; ++j)
      if (name && model.joints()[j].name == name) return j;
    return n;
  };
  // A value >= 0 from `element`'s attribute, else the file, line and what it is, in the error.
  const auto value = [&](const tinyxml2::XMLElement* element, const char* attribute,
                         const std::string& what) {
    double v = 0.0;
    if (element->QueryDoubleAttribute(attribute, &v) != tinyxml2::XML_SUCCESS || !std::isfinite(v) || v < 0.0)
      throw std::invalid_argument(urdf_path + ":" + std::to_string(element->GetLineNum()) + ": " + what +
                                  " needs " + attribute + " = a finite number >= 0");
    return v;
  };
  for (const auto* joint = robot->FirstChildElement("joint"); joint; joint = joint->NextSiblingElement("joint")) {
    const std::size_t j = index_of(joint->Attribute("name"));
    const tinyxml2::XMLElement* dynamics = joint->FirstChildElement("dynamics");
    if (j < n && dynamics && dynamics->Attribute("damping"))
      drives.damping[j] = value(dynamics, "damping", "joint '" + model.joints()[j].name + "' <dynamics>");
  }
  for (const auto* transmission = robot->FirstChildElement("transmission"); transmission;
       transmission = transmission->NextSiblingElement("transmission")) {
    const tinyxml2::XMLElement* joint = transmission->FirstChildElement("joint");
    const tinyxml2::XMLElement* actuator = transmission->FirstChildElement("actuator");
    const tinyxml2::XMLElement* rotor = actuator ? actuator->FirstChildElement("drake:rotor_inertia") : nullptr;
    if (!rotor) continue;   // a transmission for something else (ros_control's own fields)
    const char* name = joint ? joint->Attribute("name") : nullptr;
    const std::size_t j = index_of(name);
    if (j == n)
      throw std::invalid_argument(urdf_path + ":" + std::to_string(transmission->GetLineNum()) +
                                  ": transmission of " + (name ? "unknown joint '" + std::string(name) + "'" : "no joint"));
    const std::string what = "the transmission of joint '" + model.joints()[j].name + "'";
    const tinyxml2::XMLElement* ratio = actuator->FirstChildElement("drake:gear_ratio");
    const double gear = ratio ? value(ratio, "value", what + " <drake:gear_ratio>") : 1.0;
    drives.rotor_inertia[j] = value(rotor, "value", what + " <drake:rotor_inertia>") * gear * gear;
  }
  return drives;
}

JointDrives joint_drives(const std::string& urdf_path, const std::vector<double>& damping,
                         const std::vector<double>& rotor_inertia) {
  if (!damping.empty() && !rotor_inertia.empty()) return {damping, rotor_inertia};
  JointDrives drives = joint_drives_from_urdf(urdf_path);
  if (!damping.empty()) drives.damping = damping;
  if (!rotor_inertia.empty()) drives.rotor_inertia = rotor_inertia;
  return drives;
}

}  // namespace foothold::model
