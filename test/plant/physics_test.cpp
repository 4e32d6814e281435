// Plant physics without the framework (PlantCore): energy, tipping over an edge, allocation.
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <memory>
#include <new>

#include "foothold/model/robot_description.hpp"
#include "foothold/model/robot_model.hpp"
#include "foothold/plant/plant_core.hpp"
#include "test_support.hpp"

using namespace foothold;

TEST(PlantPhysics, EnergyIsConservedWithoutContactAndDamping) {
  // Free-floating robot under gravity, no contact, no damping: set it moving with joint
  // torques, then coast with zero torque and watch kinetic + potential energy. Simbody's
  // RungeKuttaMerson at 1e-10 (the plant's accurate-integrator option) for the check; the
  // default semi-explicit Euler is measured too (it is symplectic: bounded, not exact).
  for (const auto integrator : {plant::Integrator::runge_kutta_merson, plant::Integrator::semi_explicit_euler}) {
    plant::PlantOptions options;
    options.contact = false;
    options.integrator = integrator;
    options.accuracy = 1e-10;
    options.initial_joints = model::read_posture(test::source("sim/robots/hrp2/half_sitting.txt"));
    plant::PlantCore core(test::hrp2_urdf(), test::flat_scene(), options);
    std::vector<double> torque(static_cast<std::size_t>(core.joint_count()));
    for (std::size_t j = 0; j < torque.size(); ++j) torque[j] = (j % 2 ? 0.3 : -0.2);
    core.set_torques(torque.data());
    core.step_to(0.1);
    std::fill(torque.begin(), torque.end(), 0.0);
    core.set_torques(torque.data());
    const double e0 = core.mechanical_energy();
    double worst = 0;
    for (int k = 1; k <= 1000; ++k) {
      core.step_to(0.1 + k * 1e-3);
      worst = std::max(worst, std::abs(core.mechanical_energy() - e0) / std::abs(e0));
    }
    const bool accurate = integrator == plant::Integrator::runge_kutta_merson;
    std::printf("energy drift over 1 s (%s): %.3g relative (E0 = %.3f J)\n",
                accurate ? "runge_kutta_merson 1e-10" : "semi_explicit_euler 0.5 ms", worst, e0);
    if (accurate) EXPECT_LT(worst, 1e-6);
    else EXPECT_LT(worst, 1e-2);   // symplectic: bounded, informative figure
  }
}

namespace {
/// A single HRP-2-sized foot (1.2 kg, sole 0.19 x 0.115 m, 0.105 m below the frame origin)
/// with a light toe flap, so that the model has a joint.
std::string foot_urdf() {
  const std::string path = ::testing::TempDir() + "/single_foot.urdf";
  std::ofstream(path) << R"(<?xml version="1.0"?>
<robot name="foot">
  <link name="FOOT">
    <inertial><origin xyz="0.015 0 -0.08"/><mass value="1.2"/>
      <inertia ixx="0.0016" ixy="0" ixz="0" iyy="0.0039" iyz="0" izz="0.0049"/></inertial>
    <collision><origin xyz="0.015 0 -0.095"/><geometry><box size="0.19 0.115 0.02"/></geometry></collision>
  </link>
  <link name="FLAP">
    <inertial><origin xyz="0 0 0.02"/><mass value="0.05"/>
      <inertia ixx="1e-5" ixy="0" ixz="0" iyy="1e-5" iyz="0" izz="1e-5"/></inertial>
  </link>
  <joint name="FLAP_JOINT" type="revolute"><parent link="FOOT"/><child link="FLAP"/>
    <origin xyz="0.015 0 0"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" velocity="1" effort="1"/></joint>
</robot>
)";
  return path;
}

/// Ground at 0 and a 0.1 m high box whose edge runs along y at x = 0 (box for x < 0).
sim::Scene box_edge_scene() {
  sim::Scene scene = test::flat_scene();
  sim::TerrainBox box;
  box.position = {-0.5, 0.0, 0.05};
  box.size = {1.0, 1.0, 0.1};
  scene.boxes.push_back(box);
  return scene;
}

/// Pitch of the foot: angle between its z axis and the world z axis.
double tilt(const plant::PlantCore& core) {
  const Eigen::Vector4d q = core.base_quaternion_wxyz();
  const Eigen::Quaterniond quat(q[0], q[1], q[2], q[3]);
  return std::acos(std::clamp((quat * Eigen::Vector3d::UnitZ()).z(), -1.0, 1.0));
}
}  // namespace

TEST(PlantPhysics, FootHalfOverABoxEdgeTipsOver) {
  plant::PlantOptions options;
  options.feet = {"FOOT"};
  options.fall_height = -10;
  // CoM 2 cm beyond the edge, 40 % of the sole over the box.
  options.initial_base_xy = {0.005, 0.0};
  plant::PlantCore core(foot_urdf(), box_edge_scene(), options);
  EXPECT_NEAR(core.base_position().z(), 0.1 + 0.105, 1e-9);   // placed on the box top
  double max_tilt = 0;
  for (int k = 1; k <= 1000; ++k) {
    core.step_to(k * 1e-3);
    max_tilt = std::max(max_tilt, tilt(core));
  }
  std::printf("foot over the edge: tilt up to %.2f rad, ends at z = %.3f m\n", max_tilt,
              core.base_position().z());
  EXPECT_GT(max_tilt, 0.5);                          // it rotated over the edge...
  EXPECT_LT(core.base_position().z(), 0.1 + 0.105 - 0.03);   // ...and went down

  // Control: the same foot fully on the box stays put and level.
  options.initial_base_xy = {-0.3, 0.0};
  plant::PlantCore resting(foot_urdf(), box_edge_scene(), options);
  for (int k = 1; k <= 1000; ++k) resting.step_to(k * 1e-3);
  EXPECT_LT(tilt(resting), 1e-3);
  EXPECT_NEAR(resting.base_position().z(), 0.1 + 0.105, 1e-3);
  EXPECT_NEAR(resting.base_position().x(), -0.3, 1e-4);
}

namespace {
/// The foot dropped from 3 cm with its heel over a 1 cm obstacle (the shipped random
/// obstacles are 4-40 mm high) whose front edge, at x = 0, is under the sole; after 1 s.
std::unique_ptr<plant::PlantCore> foot_dropped_on_a_heel_obstacle(bool edge_contacts) {
  sim::Scene scene = test::flat_scene();
  sim::TerrainBox obstacle;
  obstacle.position = {-0.05, 0.0, 0.005};
  obstacle.size = {0.1, 0.3, 0.01};
  scene.boxes.push_back(obstacle);
  plant::PlantOptions options;
  options.feet = {"FOOT"};
  options.drop_height = 0.03;
  options.fall_height = -10;
  options.edge_contacts = edge_contacts;
  auto core = std::make_unique<plant::PlantCore>(foot_urdf(), scene, options);
  for (int k = 1; k <= 1000; ++k) core->step_to(k * 1e-3);
  return core;
}
}  // namespace

TEST(PlantPhysics, FootDroppedOnALowObstacleRestsOnItsTop) {
  // The heel must end on the top face, not pushed through the thin box. (Sole points only,
  // the default: the box's front edge then cuts 4 mm into the sole; the next test shows it,
  // and what edge_contacts changes.)
  const auto dropped = foot_dropped_on_a_heel_obstacle(false);
  const plant::PlantCore& core = *dropped;
  int heel_points = 0;
  for (std::size_t i = 0; i < core.contact_points().size(); ++i) {
    if (core.contact_points()[i].local.x() > -0.07) continue;
    ++heel_points;
    EXPECT_GT(core.contact_samples()[i].position.z(), 0.008) << "heel point " << i << " sank";
    EXPECT_LT(core.contact_samples()[i].distance, 0.0) << "heel point " << i << " not touching";
  }
  EXPECT_EQ(heel_points, 2);
  EXPECT_GT(tilt(core), 0.02);   // resting toe-down on the ground, heel up on the obstacle
}

TEST(PlantPhysics, WithEdgeContactsAnObstacleEdgeHoldsTheSoleInsteadOfCuttingIntoIt) {
  // The same drop. The sole spans x from -0.08 to 0.11; the foot's mass centre (x = 0.015) is
  // in front of the obstacle's edge (x = 0). A rigid sole cannot have its heel on the top and
  // its toe on the ground: the edge would be 4 mm inside it. Sole points alone let that happen
  // (the default model); with edge contacts the foot rests on the edge and the toe, heel up.
  // How far the obstacle's front edge (x = 0, z = 0.01) is inside the sole, at y = 0.
  auto edge_depth_in_sole = [](const plant::PlantCore& core) {
    const Eigen::Vector4d q = core.base_quaternion_wxyz();
    const Eigen::Matrix3d R = Eigen::Quaterniond(q[0], q[1], q[2], q[3]).toRotationMatrix();
    return (R.transpose() * (Eigen::Vector3d(0, 0, 0.01) - core.base_position())).z() + 0.105;
  };
  for (const bool edges : {false, true}) {
    const auto dropped = foot_dropped_on_a_heel_obstacle(edges);
    const plant::PlantCore& core = *dropped;
    const double depth = edge_depth_in_sole(core);
    double edge_force = 0.0, deepest = 0.0;
    for (const auto& e : core.edge_contacts()) {
      if (!e.active) continue;
      edge_force += e.force.z();
      deepest = std::max(deepest, e.depth);
    }
    std::printf("edge_contacts %d: edge %.2f mm inside the sole, it carries %.1f N\n", edges, 1e3 * depth,
                edge_force);
    if (!edges) {
      EXPECT_GT(depth, 0.003);                // the artefact the option removes
      EXPECT_TRUE(core.edge_contacts().empty());
      continue;
    }
    const double weight = 1.25 * 9.81;
    EXPECT_NEAR(depth, deepest, 1e-4);        // the samples are the edge where it is
    EXPECT_LT(depth, 2e-4);                   // held at the penalty depth of its share
    EXPECT_GT(edge_force, 0.6 * weight);      // the edge carries most of the weight (the toe the rest)
    EXPECT_NEAR(core.foot_wrenches()[0].force.z(), weight, 0.02 * weight);
    for (std::size_t i = 0; i < core.contact_points().size(); ++i) {
      if (core.contact_points()[i].local.x() >= -0.07) continue;
      EXPECT_GT(core.contact_samples()[i].distance, 0.002) << "heel point " << i << " still on the top";
    }
    EXPECT_GT(tilt(core), 0.02);              // toe down on the ground, over the edge
  }
}

TEST(PlantPhysics, EdgeContactsNeedASoleThickerThanTheirEntryDepth) {
  plant::PlantOptions options;
  options.feet = {"FOOT"};
  options.edge_contacts = true;
  options.sole_box = {0.015, 0.0, -0.104, 0.19, 0.115, 0.002};   // 2 mm thick
  try {
    plant::PlantCore core(foot_urdf(), test::flat_scene(), options);
    FAIL() << "accepted a 2 mm sole with edge contacts";
  } catch (const plant::PlantError& e) {
    EXPECT_NE(std::string(e.what()).find("too thin for edge_contacts"), std::string::npos) << e.what();
  }
  options.edge_contacts = false;   // points only: fine
  EXPECT_NO_THROW(plant::PlantCore(foot_urdf(), test::flat_scene(), options));
}

TEST(PlantPhysics, FootOnARampSticksBelowTheFrictionAngleAndSlidesAbove) {
  // A 0.3 rad ramp (tan = 0.31): mu = 0.8 holds the foot, mu = 0.2 lets it slide.
  for (const double mu : {0.8, 0.2}) {
    sim::Scene scene = sim::parse_scene(
        "<scene><ramp start='-1 0 0' length='4' width='1' slope='0.3' thickness='0.5' friction='" +
            std::to_string(mu) + "'/></scene>",
        "ramp.xml");
    plant::PlantOptions options;
    options.feet = {"FOOT"};
    options.fall_height = -10;
    options.initial_base_xy = {1.5, 0.0};
    plant::PlantCore core(foot_urdf(), scene, options);
    // Placed level on the slope: it tips onto it within a few tenths of a second, then
    // sticks or slides.
    core.step_to(0.6);
    const Eigen::Vector3d p0 = core.base_position();
    core.step_to(0.8);
    const Eigen::Vector3d p1 = core.base_position();
    core.step_to(1.0);
    const Eigen::Vector3d p2 = core.base_position();
    if (mu > 0.5) {
      core.step_to(2.0);
      const double travel = (core.base_position() - p2).norm();
      std::printf("foot on a 0.3 rad ramp, mu %.1f: moved %.3g m in 1 s\n", mu, travel);
      EXPECT_LT(travel, 1e-4);
    } else {
      // Sliding: Coulomb friction gives a = g (sin a - mu cos a) along the slope.
      const double acceleration = ((p2 - p1).norm() - (p1 - p0).norm()) / (0.2 * 0.2);
      const double expected = 9.81 * (std::sin(0.3) - mu * std::cos(0.3));
      std::printf("foot on a 0.3 rad ramp, mu %.1f: slides at %.4f m/s^2 (Coulomb: %.4f)\n", mu,
                  acceleration, expected);
      EXPECT_NEAR(acceleration, expected, 0.02 * expected);
    }
  }
}

TEST(PlantPhysics, FallMonitorNamesTheLinkOrTheHeight) {
  plant::PlantOptions options;
  options.initial_joints = model::read_posture(test::source("sim/robots/hrp2/half_sitting.txt"));
  options.joint_damping = {2.0};
  options.rotor_inertia = {0.05};
  plant::PlantCore core(test::hrp2_urdf(), test::flat_scene(), options);
  // No torque: the robot collapses; the verdict comes before the waist reaches the floor
  // (a knee, a hand or the waist box touches, or the waist goes below 0.4 m).
  std::string verdict;
  for (int k = 1; k <= 5000 && verdict.empty(); ++k) {
    core.step_to(k * 1e-3);
    verdict = core.fall_verdict();
  }
  std::printf("unpowered robot: %s\n", verdict.c_str());
  ASSERT_FALSE(verdict.empty());
  EXPECT_EQ(verdict.rfind("fall: ", 0), 0u);
  EXPECT_NE(verdict.find(" at t = "), std::string::npos);
  EXPECT_GT(core.base_position().z(), 0.1);   // caught while falling, not after
  EXPECT_GT(core.time(), 0.1);
}

TEST(PlantPhysics, TorquesAreClampedToTheEffortLimits) {
  plant::PlantOptions options;
  options.effort_limit_scale = 0.5;
  plant::PlantCore core(test::hrp2_urdf(), test::flat_scene(), options);
  std::vector<double> torque(static_cast<std::size_t>(core.joint_count()));
  for (std::size_t j = 0; j < torque.size(); ++j) torque[j] = j % 2 ? 1e6 : -1e6;
  core.set_torques(torque.data());
  for (std::size_t j = 0; j < torque.size(); ++j) {
    const double limit = 0.5 * core.model().joints()[j].effort_limit;
    EXPECT_DOUBLE_EQ(core.applied_torques()[j], j % 2 ? limit : -limit) << core.model().joints()[j].name;
  }
}
