// The HRP-2-class model (sim/robots/hrp2): structure, mass, CoM in half-sitting, soles, limits.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <fstream>

#include "foothold/model/robot_description.hpp"
#include "foothold/model/robot_model.hpp"
#include "foothold/plant/plant_core.hpp"

namespace {
std::string source(const std::string& relative) { return std::string(FOOTHOLD_SOURCE_DIR) + "/" + relative; }
const std::string kUrdf = source("sim/robots/hrp2/hrp2.urdf");
const std::string kPosture = source("sim/robots/hrp2/half_sitting.txt");
}  // namespace

using foothold::model::RobotModel;

TEST(Hrp2Model, ThirtyRevoluteJointsWithLimits) {
  const RobotModel model = RobotModel::from_urdf_file(kUrdf);
  ASSERT_EQ(model.nj(), 30);
  EXPECT_EQ(model.bodies()[0].name, "BODY");   // the waist is the free-flyer base
  for (const auto& joint : model.joints()) {
    EXPECT_EQ(joint.type, foothold::model::JointType::Revolute) << joint.name;
    EXPECT_TRUE(std::isfinite(joint.lower_position) && std::isfinite(joint.upper_position)) << joint.name;
    EXPECT_LT(joint.lower_position, joint.upper_position) << joint.name;
    EXPECT_GT(joint.velocity_limit, 0.0) << joint.name;
    EXPECT_TRUE(std::isfinite(joint.velocity_limit)) << joint.name;
    EXPECT_GT(joint.effort_limit, 0.0) << joint.name;
    EXPECT_TRUE(std::isfinite(joint.effort_limit)) << joint.name;
  }
  for (const char* prefix : {"RLEG_JOINT", "LLEG_JOINT"})
    for (int k = 0; k < 6; ++k) EXPECT_NO_THROW(model.joint_index(prefix + std::to_string(k)));
  for (const char* prefix : {"RARM_JOINT", "LARM_JOINT"})
    for (int k = 0; k < 7; ++k) EXPECT_NO_THROW(model.joint_index(prefix + std::to_string(k)));
  for (const char* name : {"CHEST_JOINT0", "CHEST_JOINT1", "HEAD_JOINT0", "HEAD_JOINT1"})
    EXPECT_NO_THROW(model.joint_index(name));
  // The order deploy/stand_flat.xml and the README rely on.
  EXPECT_EQ(model.joint_index("CHEST_JOINT0"), 0);
  EXPECT_EQ(model.joint_index("HEAD_JOINT0"), 2);
  EXPECT_EQ(model.joint_index("LARM_JOINT0"), 4);
  EXPECT_EQ(model.joint_index("RARM_JOINT0"), 11);
  EXPECT_EQ(model.joint_index("LLEG_JOINT0"), 18);
  EXPECT_EQ(model.joint_index("RLEG_JOINT0"), 24);
}

TEST(Hrp2Model, MassAndHalfSittingCentreOfMass) {
  const RobotModel model = RobotModel::from_urdf_file(kUrdf);
  EXPECT_NEAR(model.total_mass(), 58.0, 3.0);
  Eigen::VectorXd q = Eigen::VectorXd::Zero(model.nq());
  q[6] = 1.0;   // identity quaternion (x, y, z, w)
  const auto posture = foothold::model::read_posture(kPosture);
  EXPECT_EQ(posture.size(), 30u);
  for (const auto& [name, angle] : posture) q[7 + model.joint_index(name)] = angle;
  auto data = foothold::model::make_data(model);
  foothold::model::forward_kinematics(model, data, q);
  const auto& right = foothold::model::frame_placement(data, model.frame_index("RLEG_LINK5"));
  const auto& left = foothold::model::frame_placement(data, model.frame_index("LLEG_LINK5"));
  // Feet flat, level, 0.105 m ankle height: the soles are on z = sole_z.
  EXPECT_NEAR(right.translation.z(), left.translation.z(), 1e-12);
  EXPECT_TRUE(right.rotation.isIdentity(1e-6));
  const double sole_z = right.translation.z() - 0.105;
  const Eigen::Vector3d com = foothold::model::center_of_mass(model, data);
  const double com_height = com.z() - sole_z;
  EXPECT_NEAR(com_height, 0.81, 0.03);
  RecordProperty("com_height_half_sitting", std::to_string(com_height));
  // Statically balanced: the CoM projects between the ankles, inside the soles.
  EXPECT_GT(com.x() - right.translation.x(), -0.08);
  EXPECT_LT(com.x() - right.translation.x(), 0.11);
  EXPECT_NEAR(com.y(), 0.0, 1e-9);
}

TEST(Hrp2Model, SoleContactPointsAndStandingHeight) {
  foothold::plant::PlantOptions options;
  options.feet = foothold::model::read_robot_description(source("sim/robots/hrp2/robot.xml")).feet;
  options.initial_joints = foothold::model::read_posture(kPosture);
  foothold::sim::Scene flat;
  flat.has_ground = true;
  foothold::plant::PlantCore plant(kUrdf, flat, options);
  int corners[2] = {0, 0};
  for (std::size_t i = 0; i < plant.contact_points().size(); ++i) {
    const auto& point = plant.contact_points()[i];
    if (point.foot < 0) continue;
    const double side = point.link == "RLEG_LINK5" ? 1.0 : -1.0;   // left mirrors y
    EXPECT_NEAR(point.local.z(), -0.105, 1e-12) << point.link;
    const double x = point.local.x(), y = side * point.local.y();
    EXPECT_TRUE(std::abs(x - 0.11) < 1e-12 || std::abs(x + 0.08) < 1e-12 || std::abs(x - 0.015) < 1e-12) << x;
    EXPECT_TRUE(std::abs(y + 0.045) < 1e-12 || std::abs(y - 0.07) < 1e-12) << y;
    if (std::abs(x - 0.015) > 1e-9) ++corners[point.foot];
    // Feet exactly on the ground at t = 0.
    EXPECT_NEAR(plant.contact_samples()[i].distance, 0.0, 1e-9);
  }
  EXPECT_EQ(corners[0], 4);
  EXPECT_EQ(corners[1], 4);
  EXPECT_NEAR(plant.center_of_mass().z(), 0.81, 0.03);
  EXPECT_GT(plant.base_position().z(), 0.6);   // the waist
}

// The stance the pattern generator starts from (model::standing_stance, this project's
// kinematics) is where the plant (Simbody) starts the robot: the CoM height above the soles,
// the right foot's place and the feet's distance.
TEST(Hrp2Model, TheStandingStanceIsWhereThePlantStartsTheRobot) {
  const auto description = foothold::model::read_robot_description(source("sim/robots/hrp2/robot.xml"));
  const foothold::model::StandingStance stance = foothold::model::standing_stance(description);
  foothold::plant::PlantOptions options;
  options.feet = description.feet;
  options.initial_joints = foothold::model::read_posture(description.posture);
  foothold::sim::Scene flat;
  flat.has_ground = true;
  foothold::plant::PlantCore plant(kUrdf, flat, options);
  EXPECT_NEAR(stance.com_height, plant.center_of_mass().z(), 1e-9);
  // The mean of each sole's contact points is its centre (a symmetric grid).
  Eigen::Vector3d centre[2] = {Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()};
  int count[2] = {0, 0};
  for (std::size_t i = 0; i < plant.contact_points().size(); ++i) {
    const int foot = plant.contact_points()[i].foot;
    if (foot < 0) continue;
    centre[foot] += plant.contact_samples()[i].position;
    ++count[foot];
  }
  ASSERT_GT(count[0], 0);
  ASSERT_GT(count[1], 0);
  centre[0] /= count[0];
  centre[1] /= count[1];
  EXPECT_NEAR(stance.right_foot.z(), 0.0, 1e-9);   // yaw
  EXPECT_NEAR(centre[0].x(), stance.right_foot.x() + stance.sole.centre.x(), 1e-9);
  EXPECT_NEAR(centre[0].y(), stance.right_foot.y() + stance.sole.centre.y(), 1e-9);
  // The left sole mirrors the right one about the left foot's frame.
  EXPECT_NEAR(centre[1].y() - centre[0].y(), stance.feet_distance - 2 * stance.sole.centre.y(), 1e-9);
  EXPECT_NEAR(stance.feet_distance, 0.19, 1e-3);   // HRP-2 half-sitting
}

TEST(Hrp2Model, BadPostureFilesNameFileLineOrJoint) {
  const std::string path = ::testing::TempDir() + "/bad_posture.txt";
  std::ofstream(path) << "# comment\nRLEG_JOINT3 0.5\nRLEG_JOINT2 abc\n";
  try {
    foothold::model::read_posture(path);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find(path + ":3:"), std::string::npos) << e.what();
  }
  foothold::plant::PlantOptions options;
  options.initial_joints = {{"NO_SUCH_JOINT", 0.1}};
  foothold::sim::Scene flat;
  flat.has_ground = true;
  try {
    foothold::plant::PlantCore plant(kUrdf, flat, options);
    FAIL();
  } catch (const foothold::plant::PlantError& e) {
    EXPECT_NE(std::string(e.what()).find("'NO_SUCH_JOINT'"), std::string::npos) << e.what();
  }
  options.initial_joints = {{"RLEG_JOINT3", 3.0}};   // knee beyond its 150 deg limit
  try {
    foothold::plant::PlantCore plant(kUrdf, flat, options);
    FAIL();
  } catch (const foothold::plant::PlantError& e) {
    EXPECT_NE(std::string(e.what()).find("RLEG_JOINT3"), std::string::npos) << e.what();
  }
}

// The shared JVRC-1 model (when present) also builds as a plant: another robot, no code change.
TEST(Hrp2Model, SharedJvrc1LoadsWhenPresent) {
  const char* env = std::getenv("FOOTHOLD_SHARED_DIR");
  const std::string shared = env ? env : source("../shared");
  const std::string urdf = shared + "/robots/jvrc1/jvrc1.urdf";
  if (!std::ifstream(urdf)) GTEST_SKIP() << urdf << " not found";
  const RobotModel model = RobotModel::from_urdf_file(urdf);
  EXPECT_GT(model.nj(), 20);
}
