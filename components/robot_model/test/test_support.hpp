// Shared fixtures for the robot_model tests: small inline URDFs and the jvrc1 location.
#pragma once

#include <gtest/gtest.h>

#include <cstdlib>
#include <fstream>
#include <string>

#include "foothold/model/robot_model.hpp"

namespace foothold::model::test {

/// Two-link pendulum hanging from a free-flying box. Off-centre, rotated inertials.
inline const char* kPendulumUrdf = R"(
<robot name="pendulum">
  <link name="base">
    <inertial><origin xyz="0.01 -0.02 0.03" rpy="0.1 0.2 0.3"/><mass value="2.0"/>
      <inertia ixx="0.05" ixy="0.001" ixz="-0.002" iyy="0.06" iyz="0.003" izz="0.07"/></inertial>
  </link>
  <link name="link1">
    <inertial><origin xyz="0 0 -0.25" rpy="0 0 0"/><mass value="1.0"/>
      <inertia ixx="0.02" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="0.001"/></inertial>
  </link>
  <link name="link2">
    <inertial><origin xyz="0.02 0.01 -0.2" rpy="0.3 -0.2 0.1"/><mass value="0.7"/>
      <inertia ixx="0.01" ixy="0.0005" ixz="0" iyy="0.012" iyz="0" izz="0.004"/></inertial>
  </link>
  <joint name="shoulder" type="revolute">
    <parent link="base"/><child link="link1"/>
    <origin xyz="0.1 0 -0.05" rpy="0 0.2 0"/><axis xyz="0 1 0"/>
    <limit lower="-2" upper="2" effort="50" velocity="5"/>
  </joint>
  <joint name="elbow" type="revolute">
    <parent link="link1"/><child link="link2"/>
    <origin xyz="0 0.02 -0.5" rpy="0.1 0 -0.3"/><axis xyz="1 1 0"/>
    <limit lower="-1.5" upper="2.5" effort="30" velocity="6"/>
  </joint>
</robot>
)";

/// Branching tree: fixed joints (massless sensor leaf, massive merged chest), revolute,
/// prismatic and continuous joints, two branches.
inline const char* kTreeUrdf = R"(
<robot name="tree">
  <link name="pelvis">
    <inertial><origin xyz="0 0 0.05" rpy="0 0 0.4"/><mass value="5.0"/>
      <inertia ixx="0.1" ixy="0.01" ixz="0" iyy="0.12" iyz="-0.01" izz="0.08"/></inertial>
  </link>
  <link name="imu"/>
  <link name="chest">
    <inertial><origin xyz="0.02 0 0.15" rpy="0.2 0 0"/><mass value="8.0"/>
      <inertia ixx="0.3" ixy="0" ixz="0.02" iyy="0.25" iyz="0" izz="0.2"/></inertial>
  </link>
  <link name="head_camera"/>
  <link name="l_upper">
    <inertial><origin xyz="0 0.05 -0.1" rpy="0 0 0"/><mass value="1.5"/>
      <inertia ixx="0.02" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="0.005"/></inertial>
  </link>
  <link name="l_slide">
    <inertial><origin xyz="0.01 0 -0.05" rpy="0.5 0.1 0"/><mass value="0.8"/>
      <inertia ixx="0.004" ixy="0.0001" ixz="0" iyy="0.005" iyz="0" izz="0.002"/></inertial>
  </link>
  <link name="l_wheel">
    <inertial><origin xyz="0 0 0" rpy="0 0 0"/><mass value="0.3"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.0018"/></inertial>
  </link>
  <link name="r_thigh">
    <inertial><origin xyz="0 0 -0.2" rpy="0 0 0"/><mass value="3.0"/>
      <inertia ixx="0.05" ixy="0" ixz="0" iyy="0.05" iyz="0" izz="0.01"/></inertial>
  </link>
  <link name="r_shank">
    <inertial><origin xyz="0 0.01 -0.2" rpy="0 0.1 0"/><mass value="2.0"/>
      <inertia ixx="0.03" ixy="0" ixz="0" iyy="0.03" iyz="0" izz="0.006"/></inertial>
  </link>
  <link name="r_foot">
    <inertial><origin xyz="0.05 0 -0.03" rpy="0 0 0"/><mass value="1.0"/>
      <inertia ixx="0.002" ixy="0" ixz="0" iyy="0.004" iyz="0" izz="0.004"/></inertial>
  </link>
  <link name="r_sole"/>
  <joint name="imu_joint" type="fixed">
    <parent link="pelvis"/><child link="imu"/><origin xyz="0.05 0 0.1" rpy="0 0 1.0"/>
  </joint>
  <joint name="torso_fixed" type="fixed">
    <parent link="pelvis"/><child link="chest"/><origin xyz="0 0 0.2" rpy="0 0.1 0"/>
  </joint>
  <joint name="camera_joint" type="fixed">
    <parent link="chest"/><child link="head_camera"/><origin xyz="0.1 0 0.4" rpy="0.2 0.3 0"/>
  </joint>
  <joint name="l_shoulder" type="revolute">
    <parent link="chest"/><child link="l_upper"/><origin xyz="0 0.2 0.3" rpy="0.3 0 0"/>
    <axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="40" velocity="4"/>
  </joint>
  <joint name="l_telescope" type="prismatic">
    <parent link="l_upper"/><child link="l_slide"/><origin xyz="0 0 -0.25" rpy="0 0 0"/>
    <axis xyz="0.2 0 -1"/><limit lower="-0.1" upper="0.2" effort="100" velocity="0.5"/>
  </joint>
  <joint name="l_spin" type="continuous">
    <parent link="l_slide"/><child link="l_wheel"/><origin xyz="0 0.05 -0.1" rpy="0 1.2 0"/>
    <axis xyz="0 0 1"/>
  </joint>
  <joint name="r_hip" type="revolute">
    <parent link="pelvis"/><child link="r_thigh"/><origin xyz="0 -0.1 -0.05" rpy="0 0 0"/>
    <axis xyz="1 0 0"/><limit lower="-0.5" upper="0.8" effort="100" velocity="6"/>
  </joint>
  <joint name="r_knee" type="revolute">
    <parent link="r_thigh"/><child link="r_shank"/><origin xyz="0 0 -0.4" rpy="0 0 0"/>
    <axis xyz="0 1 0"/><limit lower="0" upper="2.2" effort="100" velocity="6"/>
  </joint>
  <joint name="r_ankle" type="revolute">
    <parent link="r_shank"/><child link="r_foot"/><origin xyz="0 0 -0.4" rpy="0 0 0.1"/>
    <axis xyz="0 1 0.3"/><limit lower="-1" upper="1" effort="60" velocity="6"/>
  </joint>
  <joint name="r_sole_joint" type="fixed">
    <parent link="r_foot"/><child link="r_sole"/><origin xyz="0.05 0 -0.06" rpy="0 0 0"/>
  </joint>
</robot>
)";

/// Path of the shared jvrc1 URDF ($FOOTHOLD_SHARED_DIR or <repo>/../shared), empty if absent.
inline std::string jvrc1Path() {
  const char* env = std::getenv("FOOTHOLD_SHARED_DIR");
  const std::string shared = env != nullptr && *env != '\0' ? std::string(env) : std::string(FOOTHOLD_SOURCE_DIR) + "/../shared";
  const std::string path = shared + "/robots/jvrc1/jvrc1.urdf";
  return std::ifstream(path).good() ? path : std::string();
}

#define FOOTHOLD_REQUIRE_JVRC1(path_var)                                                  \
  const std::string path_var = ::foothold::model::test::jvrc1Path();                      \
  if (path_var.empty()) GTEST_SKIP() << "jvrc1.urdf not found (set FOOTHOLD_SHARED_DIR)"

/// The models the property tests iterate over: name -> loader.
inline RobotModel loadNamed(const std::string& name) {
  if (name == "pendulum") return RobotModel::from_urdf_string(kPendulumUrdf, "pendulum");
  if (name == "tree") return RobotModel::from_urdf_string(kTreeUrdf, "tree");
  // foothold's own HRP-2-class robot (sim/robots/hrp2), shipped with the repository.
  if (name == "hrp2")
    return RobotModel::from_urdf_file(std::string(FOOTHOLD_SOURCE_DIR) + "/sim/robots/hrp2/hrp2.urdf");
  return RobotModel::from_urdf_file(jvrc1Path());
}

}  // namespace foothold::model::test
