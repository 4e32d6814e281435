// URDF loading: structure, ordering, frames, limits, merged inertia and malformed inputs.
#include <cmath>
#include <fstream>
#include <stdexcept>

#include "foothold/model/sole.hpp"
#include "test_support.hpp"

namespace foothold::model {
namespace {

using test::kPendulumUrdf;
using test::kTreeUrdf;

TEST(UrdfLoading, PendulumStructure) {
  const RobotModel model = RobotModel::from_urdf_string(kPendulumUrdf, "pendulum");
  EXPECT_EQ(model.name(), "pendulum");
  EXPECT_EQ(model.nj(), 2);
  EXPECT_EQ(model.nq(), 9);
  EXPECT_EQ(model.nv(), 8);
  EXPECT_EQ(model.nbodies(), 3);
  EXPECT_EQ(model.joint_names(), (std::vector<std::string>{"shoulder", "elbow"}));
  EXPECT_NEAR(model.total_mass(), 3.7, 1e-12);
  EXPECT_EQ(model.joints()[1].idx_q, 8);
  EXPECT_EQ(model.joints()[1].idx_v, 7);
  EXPECT_DOUBLE_EQ(model.lower_position_limits()[1], -1.5);
  EXPECT_DOUBLE_EQ(model.upper_position_limits()[1], 2.5);
  EXPECT_DOUBLE_EQ(model.velocity_limits()[0], 5.0);
  EXPECT_DOUBLE_EQ(model.effort_limits()[1], 30.0);
  EXPECT_NEAR(model.bodies()[2].axis.norm(), 1.0, 1e-15);  // axis normalized
}

TEST(UrdfLoading, TreeMergesFixedJointsAndKeepsFrames) {
  const RobotModel model = RobotModel::from_urdf_string(kTreeUrdf, "tree");
  // Depth-first from the root, siblings in joint-name order: at the pelvis imu_joint < r_hip <
  // torso_fixed, so the leg comes before the arm hanging below the (fixed) chest.
  EXPECT_EQ(model.joint_names(),
            (std::vector<std::string>{"r_hip", "r_knee", "r_ankle", "l_shoulder", "l_telescope", "l_spin"}));
  EXPECT_EQ(model.nbodies(), 7);
  EXPECT_EQ(model.nv(), 12);
  EXPECT_NEAR(model.total_mass(), 5.0 + 8.0 + 1.5 + 0.8 + 0.3 + 3.0 + 2.0 + 1.0, 1e-12);
  // The chest (fixed) is merged into the base body.
  EXPECT_NEAR(model.bodies()[0].inertia.mass, 13.0, 1e-12);
  EXPECT_EQ(model.bodies()[0].name, "pelvis");
  for (const char* name : {"pelvis", "imu", "chest", "head_camera", "l_upper", "l_slide", "l_wheel", "r_thigh",
                           "r_shank", "r_foot", "r_sole", "imu_joint", "torso_fixed", "r_knee"}) {
    EXPECT_TRUE(model.has_frame(name)) << name;
  }
  const Frame& camera = model.frames()[static_cast<std::size_t>(model.frame_index("head_camera"))];
  EXPECT_EQ(camera.body, 0);
  EXPECT_EQ(camera.type, FrameType::Link);
  const Frame& sole = model.frames()[static_cast<std::size_t>(model.frame_index("r_sole"))];
  EXPECT_EQ(model.bodies()[static_cast<std::size_t>(sole.body)].name, "r_foot");
  EXPECT_NEAR((sole.placement.translation - Eigen::Vector3d(0.05, 0, -0.06)).norm(), 0.0, 1e-15);
  // Continuous joint: unbounded.
  const JointInfo& spin = model.joints()[static_cast<std::size_t>(model.joint_index("l_spin"))];
  EXPECT_EQ(spin.type, JointType::Continuous);
  EXPECT_TRUE(std::isinf(spin.lower_position) && std::isinf(spin.upper_position));
  EXPECT_EQ(model.joints()[4].type, JointType::Prismatic);
  EXPECT_THROW(model.frame_index("nope"), ModelError);
  EXPECT_THROW(model.joint_index("imu_joint"), ModelError);
}

TEST(UrdfLoading, Jvrc1) {
  FOOTHOLD_REQUIRE_JVRC1(path);
  const RobotModel model = RobotModel::from_urdf_file(path);
  EXPECT_EQ(model.nj(), 44);
  EXPECT_EQ(model.nq(), 51);
  EXPECT_EQ(model.nv(), 50);
  EXPECT_EQ(model.bodies()[0].name, "base_link");
  EXPECT_GT(model.total_mass(), 30.0);
  EXPECT_EQ(model.nframes(), 60 + 59);  // every link + every joint
  for (const auto& joint : model.joints()) {
    EXPECT_LT(joint.lower_position, joint.upper_position) << joint.name;
  }
  EXPECT_TRUE(model.has_frame("R_ANKLE_P_S"));
  EXPECT_TRUE(model.has_frame("L_ANKLE_P_S"));
}

// ---------------------------------------------------------------------------------------------
// Malformed descriptions: the message must name the offending link / joint.
// ---------------------------------------------------------------------------------------------
std::string loadError(const std::string& xml) {
  try {
    RobotModel::from_urdf_string(xml, "sample.urdf");
  } catch (const ModelError& e) {
    return e.what();
  }
  return "<no error>";
}

std::string link(const std::string& name, const std::string& inertial = "<inertial><mass value=\"1\"/>"
                                                                         "<inertia ixx=\"0.01\" ixy=\"0\" ixz=\"0\" iyy=\"0.01\" iyz=\"0\" izz=\"0.01\"/></inertial>") {
  return "<link name=\"" + name + "\">" + inertial + "</link>";
}
std::string joint(const std::string& name, const std::string& type, const std::string& parent, const std::string& child,
                  const std::string& axis = "0 0 1") {
  return "<joint name=\"" + name + "\" type=\"" + type + "\"><parent link=\"" + parent + "\"/><child link=\"" +
         child + "\"/><axis xyz=\"" + axis + "\"/><limit lower=\"-1\" upper=\"1\" effort=\"1\" velocity=\"1\"/></joint>";
}
std::string robot(const std::string& body) { return "<robot name=\"bad\">" + body + "</robot>"; }

TEST(UrdfLoading, SingleRigidBody) {
  // No joints at all: a free-floating rigid body, A is its spatial inertia.
  const RobotModel model = RobotModel::from_urdf_string(robot(link("solo")), "solo");
  EXPECT_EQ(model.nj(), 0);
  EXPECT_EQ(model.nv(), 6);
  RobotData data = make_data(model);
  const Eigen::VectorXd q = neutral_configuration(model);
  const Eigen::MatrixXd A = crba(model, data, q);
  EXPECT_LT((A - model.bodies()[0].inertia.matrix()).norm(), 1e-15);
  EXPECT_NEAR(generalized_gravity(model, data, q)[2], 9.81, 1e-12);  // holds its weight
  Eigen::MatrixXd J(6, 6);
  forward_kinematics(model, data, q);
  frame_jacobian(model, data, model.frame_index("solo"), ReferenceFrame::LocalWorldAligned, J);
  EXPECT_LT((J - Eigen::MatrixXd::Identity(6, 6)).norm(), 1e-15);
}

TEST(UrdfLoading, RejectsLinkWithTwoParents) {
  const std::string msg = loadError(robot(link("a") + link("b") + link("c") + joint("j1", "revolute", "a", "b") +
                                          joint("j2", "revolute", "a", "c") + joint("j3", "revolute", "b", "c")));
  EXPECT_NE(msg.find("sample.urdf"), std::string::npos) << msg;
  EXPECT_NE(msg.find("'c'"), std::string::npos) << msg;
  EXPECT_NE(msg.find("not a tree"), std::string::npos) << msg;
}

TEST(UrdfLoading, RejectsCycle) {
  // a -> b -> c -> b is caught as two parents of b; a pure cycle has no root (urdfdom).
  const std::string cyc = loadError(robot(link("a") + link("b") + joint("j1", "revolute", "a", "b") +
                                          joint("j2", "revolute", "b", "a")));
  EXPECT_NE(cyc.find("sample.urdf"), std::string::npos) << cyc;
  EXPECT_NE(cyc.find("root"), std::string::npos) << cyc;
  // Disconnected cycle next to a valid root.
  const std::string off = loadError(robot(link("root") + link("x") + link("y") + joint("jx", "revolute", "x", "y") +
                                          joint("jy", "revolute", "y", "x")));
  EXPECT_NE(off.find("not connected to the root"), std::string::npos) << off;
}

TEST(UrdfLoading, RejectsMissingParentLink) {
  const std::string msg = loadError(robot(link("a") + link("b") + joint("j1", "revolute", "ghost", "b")));
  EXPECT_NE(msg.find("ghost"), std::string::npos) << msg;
  EXPECT_NE(msg.find("j1"), std::string::npos) << msg;
}

TEST(UrdfLoading, RejectsBadMass) {
  const std::string zero = loadError(robot(
      link("a") + link("b", "<inertial><mass value=\"0\"/><inertia ixx=\"1\" ixy=\"0\" ixz=\"0\" iyy=\"1\" iyz=\"0\" izz=\"1\"/></inertial>") +
      joint("j", "revolute", "a", "b")));
  EXPECT_NE(zero.find("link 'b'"), std::string::npos) << zero;
  EXPECT_NE(zero.find("mass"), std::string::npos) << zero;
  const std::string negative = loadError(robot(
      link("a") + link("b", "<inertial><mass value=\"-2\"/><inertia ixx=\"1\" ixy=\"0\" ixz=\"0\" iyy=\"1\" iyz=\"0\" izz=\"1\"/></inertial>") +
      joint("j", "revolute", "a", "b")));
  EXPECT_NE(negative.find("link 'b'"), std::string::npos) << negative;
}

TEST(UrdfLoading, RejectsBadInertia) {
  const std::string indefinite = loadError(robot(
      link("a") + link("b", "<inertial><mass value=\"1\"/><inertia ixx=\"1\" ixy=\"2\" ixz=\"0\" iyy=\"1\" iyz=\"0\" izz=\"1\"/></inertial>") +
      joint("j", "revolute", "a", "b")));
  EXPECT_NE(indefinite.find("link 'b'"), std::string::npos) << indefinite;
  EXPECT_NE(indefinite.find("positive definite"), std::string::npos) << indefinite;
  const std::string triangle = loadError(robot(
      link("a") + link("b", "<inertial><mass value=\"1\"/><inertia ixx=\"0.1\" ixy=\"0\" ixz=\"0\" iyy=\"0.1\" iyz=\"0\" izz=\"1\"/></inertial>") +
      joint("j", "revolute", "a", "b")));
  EXPECT_NE(triangle.find("link 'b'"), std::string::npos) << triangle;
  EXPECT_NE(triangle.find("triangle"), std::string::npos) << triangle;
}

TEST(UrdfLoading, MasslessLinks) {
  // A massless leaf on a fixed joint is fine (becomes a frame).
  EXPECT_NO_THROW(RobotModel::from_urdf_string(robot(link("a") + link("tip", "") + joint("f", "fixed", "a", "tip"))));
  // A massless leaf on a moving joint makes A singular: rejected, naming the joint.
  const std::string leaf = loadError(robot(link("a") + link("tip", "") + joint("spin", "revolute", "a", "tip")));
  EXPECT_NE(leaf.find("joint 'spin'"), std::string::npos) << leaf;
  EXPECT_NE(leaf.find("singular"), std::string::npos) << leaf;
  // A massless intermediate link is fine when the subtree has inertia on every axis.
  EXPECT_NO_THROW(RobotModel::from_urdf_string(robot(link("a") + link("mid", "") + link("c") +
                                                   joint("j1", "revolute", "a", "mid") +
                                                   joint("j2", "revolute", "mid", "c", "1 0 0"))));
  // ... but two collinear axes moving the same body through a massless link are singular.
  const std::string collinear = loadError(robot(link("a") + link("mid", "") + link("c") +
                                                joint("j1", "revolute", "a", "mid") + joint("j2", "revolute", "mid", "c")));
  EXPECT_NE(collinear.find("joint 'j2'"), std::string::npos) << collinear;
  // Massless root without any massive link: no mass at all.
  const std::string none = loadError(robot(link("a", "") + link("b", "") + joint("f", "fixed", "a", "b")));
  EXPECT_NE(none.find("no mass"), std::string::npos) << none;
}

TEST(UrdfLoading, RejectsFloatingPlanarAndUnknownJoints) {
  for (const char* type : {"floating", "planar"}) {
    const std::string msg = loadError(robot(link("a") + link("b") + joint("weird", type, "a", "b")));
    EXPECT_NE(msg.find("joint 'weird'"), std::string::npos) << msg;
    EXPECT_NE(msg.find(type), std::string::npos) << msg;
  }
  const std::string unknown = loadError(robot(link("a") + link("b") + joint("weird", "helical", "a", "b")));
  EXPECT_NE(unknown.find("sample.urdf"), std::string::npos) << unknown;
  EXPECT_NE(unknown.find("weird"), std::string::npos) << unknown;
}

TEST(UrdfLoading, WrapsParserAndFileErrors) {
  const std::string xml = loadError("<robot name=\"x\"><link name=\"a\"></robot>");
  EXPECT_NE(xml.find("sample.urdf"), std::string::npos) << xml;
  try {
    RobotModel::from_urdf_file("/nonexistent/robot.urdf");
    FAIL() << "expected ModelError";
  } catch (const ModelError& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/robot.urdf"), std::string::npos);
  }
}

}  // namespace
}  // namespace foothold::model

// ---------------------------------------------------------------------------
// The sole every component reads (model::foot_sole).

namespace {

std::string write_feet_urdf(const std::string& name, const std::string& left_box_origin) {
  const std::string path = ::testing::TempDir() + "/" + name + ".urdf";
  std::ofstream(path) << "<robot name=\"feet\">\n"
                         "<link name=\"base\"/>\n"
                         "<link name=\"right\"><collision><origin xyz=\"0.01 0.02 -0.09\" rpy=\"0 0 0\"/>"
                         "<geometry><box size=\"0.2 0.1 0.02\"/></geometry></collision></link>\n"
                         "<link name=\"left\"><collision><origin xyz=\"" +
                             left_box_origin +
                             "\" rpy=\"0 0 0\"/><geometry><box size=\"0.2 0.1 0.02\"/></geometry></collision></link>\n"
                             "<link name=\"bare\"/>\n"
                             "<joint name=\"r\" type=\"fixed\"><parent link=\"base\"/><child link=\"right\"/></joint>\n"
                             "<joint name=\"l\" type=\"fixed\"><parent link=\"base\"/><child link=\"left\"/></joint>\n"
                             "<joint name=\"b\" type=\"fixed\"><parent link=\"base\"/><child link=\"bare\"/></joint>\n"
                             "</robot>\n";
  return path;
}

}  // namespace

TEST(FootSole, Hrp2SoleIsItsUrdfCollisionBox) {
  const std::string urdf = std::string(FOOTHOLD_SOURCE_DIR) + "/sim/robots/hrp2/hrp2.urdf";
  const foothold::model::SoleBox sole = foothold::model::foot_sole(urdf, {"RLEG_LINK5", "LLEG_LINK5"}, {});
  EXPECT_TRUE(sole.axis_aligned());
  EXPECT_EQ(sole.height(), -0.105);
  const auto corners = sole.corners();
  EXPECT_EQ(corners[0], Eigen::Vector2d(0.11, 0.07));
  EXPECT_EQ(corners[1], Eigen::Vector2d(-0.08, 0.07));
  EXPECT_EQ(corners[2], Eigen::Vector2d(-0.08, -0.045));
  EXPECT_EQ(corners[3], Eigen::Vector2d(0.11, -0.045));
  EXPECT_EQ(sole.mirrored().corners()[1], Eigen::Vector2d(-0.08, 0.045));   // the left sole
  EXPECT_EQ(sole.mirrored().corners()[2], Eigen::Vector2d(-0.08, -0.07));
}

TEST(FootSole, AGivenSoleBoxWinsAndIsChecked) {
  const std::string urdf = write_feet_urdf("feet_given", "0.01 -0.02 -0.09");
  const foothold::model::SoleBox sole = foothold::model::foot_sole(urdf, {"bare"}, {0.02, 0, -0.09, 0.22, 0.12, 0.02});
  EXPECT_EQ(sole.centre, Eigen::Vector3d(0.02, 0, -0.09));
  EXPECT_NEAR(sole.height(), -0.1, 1e-15);
  try {
    foothold::model::foot_sole(urdf, {"right"}, {0.02, 0, -0.09});
    ADD_FAILURE() << "three values accepted";
  } catch (const std::invalid_argument& error) {
    EXPECT_NE(std::string(error.what()).find("'sole_box' has 3 values"), std::string::npos) << error.what();
  }
  EXPECT_THROW(foothold::model::foot_sole(urdf, {"right"}, {0, 0, 0, 0.2, 0, 0.02}), std::invalid_argument);
}

TEST(FootSole, ErrorsNameTheFileAndTheLink) {
  const std::string mirrored = write_feet_urdf("feet_mirrored", "0.01 -0.02 -0.09");
  EXPECT_EQ(foothold::model::foot_sole(mirrored, {"right", "left"}, {}).centre, Eigen::Vector3d(0.01, 0.02, -0.09));
  auto message = [](const std::string& urdf, std::vector<std::string> feet) {
    try {
      foothold::model::foot_sole(urdf, feet, {});
    } catch (const std::invalid_argument& error) {
      return std::string(error.what());
    }
    return std::string("no error");
  };
  const std::string missing = message(mirrored, {"right", "nowhere"});
  EXPECT_NE(missing.find(mirrored), std::string::npos) << missing;
  EXPECT_NE(missing.find("'nowhere' is not a link"), std::string::npos) << missing;
  const std::string bare = message(mirrored, {"bare"});
  EXPECT_NE(bare.find("'bare' has no <collision> box"), std::string::npos) << bare;
  // The left box not the mirror of the right one: every component mirrors the first sole.
  const std::string skewed = write_feet_urdf("feet_skewed", "0.01 0.02 -0.09");
  const std::string not_mirrored = message(skewed, {"right", "left"});
  EXPECT_NE(not_mirrored.find("not mirror images"), std::string::npos) << not_mirrored;
  // The one check of the feet count, for the plant, the detector and the stack.
  const std::string three = message(mirrored, {"right", "left", "right"});
  EXPECT_NE(three.find("give one or two foot links, not 3"), std::string::npos) << three;
  EXPECT_NE(message(mirrored, {}).find("not 0"), std::string::npos);
}

// The drives written once in the URDF: <dynamics damping> and Drake's transmission fields,
// read in model order; HRP-2's are those the deployments listed twice before.
TEST(JointDrives, Hrp2DrivesComeFromItsUrdf) {
  const std::string urdf = std::string(FOOTHOLD_SOURCE_DIR) + "/sim/robots/hrp2/hrp2.urdf";
  const foothold::model::RobotModel model = foothold::model::RobotModel::from_urdf_file(urdf);
  const foothold::model::JointDrives drives = foothold::model::joint_drives_from_urdf(urdf);
  ASSERT_EQ(drives.damping.size(), model.joints().size());
  ASSERT_EQ(drives.rotor_inertia.size(), model.joints().size());
  const std::vector<double> rotor = {0.3, 0.3, 0.05, 0.05, 0.2, 0.2, 0.1, 0.1, 0.01, 0.01, 0.01,
                                     0.2, 0.2, 0.1, 0.1, 0.01, 0.01, 0.01, 0.3, 0.3, 0.3, 0.3,
                                     0.3, 0.3, 0.3, 0.3, 0.3, 0.3, 0.3, 0.3};
  const std::vector<double> damping = {2, 2, 0.5, 0.5, 0.5, 0.5, 0.5, 0.5, 0.5, 0.5, 0.5, 0.5, 0.5, 0.5, 0.5,
                                       0.5, 0.5, 0.5, 2, 2, 2, 2, 5, 5, 2, 2, 2, 2, 5, 5};
  EXPECT_EQ(drives.rotor_inertia, rotor);
  EXPECT_EQ(drives.damping, damping);
}

namespace {
std::string write_drive_urdf(const std::string& name, const std::string& joint_extra,
                             const std::string& transmission) {
  const std::string path = ::testing::TempDir() + "/" + name + ".urdf";
  std::ofstream(path) << "<robot name=\"drive\" xmlns:drake=\"http://drake.mit.edu\">\n"
                         "<link name=\"base\"><inertial><mass value=\"1\"/><inertia ixx=\"1\" iyy=\"1\" izz=\"1\" ixy=\"0\" ixz=\"0\" iyz=\"0\"/></inertial></link>\n"
                         "<link name=\"arm\"><inertial><mass value=\"1\"/><inertia ixx=\"1\" iyy=\"1\" izz=\"1\" ixy=\"0\" ixz=\"0\" iyz=\"0\"/></inertial></link>\n"
                         "<joint name=\"j\" type=\"revolute\"><parent link=\"base\"/><child link=\"arm\"/>"
                         "<axis xyz=\"0 0 1\"/><limit lower=\"-1\" upper=\"1\" effort=\"1\" velocity=\"1\"/>" +
                             joint_extra + "</joint>\n" + transmission + "</robot>\n";
  return path;
}
std::string drive_error(const std::string& path) {
  try {
    foothold::model::joint_drives_from_urdf(path);
  } catch (const std::invalid_argument& error) {
    return error.what();
  }
  return "no error";
}
}  // namespace

TEST(JointDrives, GearRatioSquaredAbsentValuesZeroBadValuesNamed) {
  const std::string geared = write_drive_urdf(
      "drive_geared", "<dynamics damping=\"0.7\"/>",
      "<transmission name=\"t\"><joint name=\"j\"/><actuator name=\"m\">"
      "<drake:rotor_inertia value=\"2e-5\"/><drake:gear_ratio value=\"100\"/></actuator></transmission>\n");
  const foothold::model::JointDrives drives = foothold::model::joint_drives_from_urdf(geared);
  ASSERT_EQ(drives.rotor_inertia.size(), 1u);
  EXPECT_DOUBLE_EQ(drives.rotor_inertia[0], 0.2);   // 2e-5 kg m^2 behind 100:1
  EXPECT_EQ(drives.damping[0], 0.7);
  // A component's parameter wins where it is set; the URDF fills in the other.
  const foothold::model::JointDrives mixed = foothold::model::joint_drives(geared, {3.0}, {});
  EXPECT_EQ(mixed.damping, std::vector<double>{3.0});
  EXPECT_DOUBLE_EQ(mixed.rotor_inertia[0], 0.2);
  const foothold::model::JointDrives none =
      foothold::model::joint_drives_from_urdf(write_drive_urdf("drive_none", "", ""));
  EXPECT_EQ(none.rotor_inertia, std::vector<double>{0.0});
  EXPECT_EQ(none.damping, std::vector<double>{0.0});
  const std::string negative = write_drive_urdf("drive_negative", "<dynamics damping=\"-1\"/>", "");
  const std::string message = drive_error(negative);
  EXPECT_NE(message.find(negative + ":4:"), std::string::npos) << message;   // the <dynamics> line
  EXPECT_NE(message.find("joint 'j'"), std::string::npos) << message;
  const std::string unknown = drive_error(write_drive_urdf(
      "drive_unknown", "",
      "<transmission name=\"t\"><joint name=\"k\"/><actuator name=\"m\"><drake:rotor_inertia value=\"1\"/></actuator></transmission>\n"));
  EXPECT_NE(unknown.find("unknown joint 'k'"), std::string::npos) << unknown;
}
