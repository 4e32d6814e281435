// The contact detector with real FCL queries on small scenes: a foot above, on, tilted over
// and half over a box edge, and the hysteresis.
#include <gtest/gtest.h>

#include <limits>

#include <cmath>

#include "foothold/contacts/contact_detector.hpp"

using namespace foothold;
using namespace foothold::contacts;

namespace {

// HRP-2's right sole corners, ankle frame (the sole is 0.105 m below the ankle).
Foot right_foot() {
  return {"RLEG_LINK5",
          {{0.11, 0.07, -0.105}, {-0.08, 0.07, -0.105}, {-0.08, -0.045, -0.105}, {0.11, -0.045, -0.105}}};
}

sim::Scene flat_ground() {
  sim::Scene scene;
  scene.has_ground = true;
  scene.ground_height = 0.0;
  return scene;
}

Eigen::Isometry3d ankle_at(double x, double y, double z, double pitch = 0.0, double roll = 0.0) {
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.linear() = (Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitY()) *
                   Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitX()))
                      .toRotationMatrix();
  pose.translation() = Eigen::Vector3d(x, y, z);
  return pose;
}

}  // namespace

TEST(ContactDetector, AFootAboveTheGroundTouchesNothingAndFlatOnItTouchesAtFourPoints) {
  ContactDetector detector(flat_ground(), {right_foot()});
  detector.update({ankle_at(0, 0, 0.105 + 0.01)});
  EXPECT_TRUE(detector.contacts().empty());
  for (double d : detector.distances()) EXPECT_NEAR(d, 0.01, 1e-6);
  detector.update({ankle_at(0, 0, 0.105 + 0.001)});
  ASSERT_EQ(detector.contacts().size(), 4u);
  for (const auto& c : detector.contacts()) {
    EXPECT_NEAR(c.distance, 0.001, 1e-6);
    EXPECT_NEAR(c.normal_world.z(), 1.0, 1e-6);
    EXPECT_NEAR(c.position_world.z(), 0.001, 1e-9);
  }
}

TEST(ContactDetector, ATiltedFootTouchesWithItsLowestCornerOnly) {
  ContactDetector detector(flat_ground(), {right_foot()});
  // Toes down: pitch > 0 turns +x downwards; lift the ankle so that only the front corners
  // reach the ground, then roll so that only the front-left one does.
  const double pitch = 0.1, roll = -0.05;
  Eigen::Isometry3d pose = ankle_at(0, 0, 0, pitch, roll);
  double lowest = 1e9;
  for (const auto& p : right_foot().sole_points) lowest = std::min(lowest, (pose * p).z());
  pose.translation().z() = -lowest + 0.0005;
  detector.update({pose});
  ASSERT_EQ(detector.contacts().size(), 1u);
  EXPECT_EQ(detector.contacts()[0].point, 0);   // front-left (0.11, 0.07)
  EXPECT_NEAR(detector.contacts()[0].distance, 0.0005, 1e-6);
}

TEST(ContactDetector, PenetrationIsANegativeDistance) {
  ContactDetector detector(flat_ground(), {right_foot()});
  detector.update({ankle_at(0, 0, 0.105 - 0.003)});
  ASSERT_EQ(detector.contacts().size(), 4u);
  for (const auto& c : detector.contacts()) {
    EXPECT_NEAR(c.distance, -0.003, 1e-5);
    EXPECT_NEAR(c.normal_world.z(), 1.0, 1e-3);
  }
}

TEST(ContactDetector, HalfOverABoxEdgeOnlyThePointsAboveTheBoxTouch) {
  sim::Scene scene = flat_ground();
  sim::TerrainBox box;
  box.size = Eigen::Vector3d(0.2, 0.4, 0.03);          // 3 cm high, its front edge at x = 0
  box.position = Eigen::Vector3d(-0.1, 0.0, 0.015);
  scene.boxes.push_back(box);
  DetectorSettings points_only;
  points_only.edge_contacts = false;   // the box's front edge, also 1 mm under the sole: next test
  ContactDetector detector(scene, {right_foot()}, points_only);
  // The heel over the box (x < 0), the toes in the air above the ground, 1 mm above the box.
  detector.update({ankle_at(0.0, 0.0, 0.03 + 0.105 + 0.001)});
  ASSERT_EQ(detector.contacts().size(), 2u);
  for (const auto& c : detector.contacts()) {
    EXPECT_LT(c.position_local.x(), 0.0);
    EXPECT_NEAR(c.distance, 0.001, 1e-6);
  }
  const auto& d = detector.distances();
  EXPECT_NEAR(d[0], 0.031, 1e-6);   // the toes: above the ground, not the box
}

TEST(ContactDetector, WithEdgeContactsAnEdgeUnderATiltedSoleIsReportedWhereItCrossesIt) {
  // A 3 cm box whose front edge runs along y at x = 0; the sole (x in [-0.08, 0.11]) pitched
  // toes down so that the edge is 1 mm under it while every sole corner is more than 5 mm from
  // the terrain: only the edge touches, at the two sides of the sole.
  sim::Scene scene = flat_ground();
  sim::TerrainBox box;
  box.size = Eigen::Vector3d(0.2, 0.4, 0.03);
  box.position = Eigen::Vector3d(-0.1, 0.0, 0.015);
  scene.boxes.push_back(box);
  const double pitch = 0.15;                   // toes down: toe 15 mm, heel 13 mm clear
  Eigen::Isometry3d pose = ankle_at(0, 0, 0, pitch);
  // The sole's point x = 0 placed 1 mm above the edge (0, y, 0.03).
  const Eigen::Vector3d on_sole(0.0, 0.0, -0.105);
  pose.translation() = Eigen::Vector3d(0, 0, 0.031) - pose.linear() * on_sole;
  DetectorSettings settings;
  settings.edge_contacts = false;
  ContactDetector points_only(scene, {right_foot()}, settings);
  points_only.update({pose});
  for (double d : points_only.distances()) EXPECT_GT(d, 0.005);
  EXPECT_TRUE(points_only.contacts().empty());

  settings.edge_contacts = true;
  ContactDetector detector(scene, {right_foot()}, settings);
  detector.update({pose});
  ASSERT_EQ(detector.contacts().size(), 2u);
  for (const auto& c : detector.contacts()) {
    EXPECT_EQ(c.point, -1);
    EXPECT_NEAR(c.distance, 0.001 * std::cos(pitch), 1e-9);     // normal to the sole
    EXPECT_NEAR(c.position_local.z(), -0.105, 1e-12);           // on the sole face
    EXPECT_NEAR(std::abs(c.position_local.y() - 0.0125), 0.0575, 1e-9);   // at its two sides
    EXPECT_NEAR((pose * c.position_local).x(), c.position_world.x(), 1e-12);
    EXPECT_NEAR(c.position_world.z(), 0.031, 1e-3);
    EXPECT_NEAR(c.normal_world.dot(pose.linear().col(2)), 1.0, 1e-12);
  }
  // Lifted 3 mm more it stays (release at 5 mm); 3 mm beyond that it is gone.
  pose.translation().z() += 0.003 / std::cos(pitch);
  detector.update({pose});
  EXPECT_EQ(detector.contacts().size(), 2u);
  pose.translation().z() += 0.003 / std::cos(pitch);
  detector.update({pose});
  EXPECT_TRUE(detector.contacts().empty());
}

TEST(ContactDetector, WithEdgeContactsABoxUnderTheSoleIsSeenAtItsCornersOnceAndOnlyFromBelow) {
  // A 6 x 5 cm box, 4 cm high, entirely under the middle of the level sole: its top face's
  // four edges are inside the sole's rectangle, and no sole corner is over it.
  sim::Scene scene = flat_ground();
  sim::TerrainBox box;
  box.size = Eigen::Vector3d(0.06, 0.05, 0.04);
  box.position = Eigen::Vector3d(-0.02, -0.005, 0.02);
  scene.boxes.push_back(box);
  DetectorSettings settings;
  settings.edge_contacts = true;
  {
    // 1 mm above the box: each corner once (not as the end of both its edges).
    ContactDetector detector(scene, {right_foot()}, settings);
    detector.update({ankle_at(0, 0, 0.105 + 0.041)});
    ASSERT_EQ(detector.contacts().size(), 4u);
    for (const auto& c : detector.contacts()) {
      EXPECT_EQ(c.point, -1);
      EXPECT_NEAR(c.distance, 0.001, 1e-12);
      EXPECT_NEAR(std::abs(c.position_world.x() - box.position.x()), 0.03, 1e-12);
      EXPECT_NEAR(std::abs(c.position_world.y() - box.position.y()), 0.025, 1e-12);
    }
    // Pressed 5 mm into it, a touching edge stays touching.
    detector.update({ankle_at(0, 0, 0.105 + 0.035)});
    EXPECT_EQ(detector.contacts().size(), 4u);
  }
  // Met 5 mm inside the sole at once (deeper than sim::kEdgeEntryDepth): the edge came in
  // through the side of the foot, not under its sole, and is not a contact.
  ContactDetector detector(scene, {right_foot()}, settings);
  detector.update({ankle_at(0, 0, 0.105 + 0.035)});
  EXPECT_TRUE(detector.contacts().empty());
}

TEST(ContactDetector, HysteresisKeepsAContactUntilTheReleaseDistance) {
  DetectorSettings settings;
  settings.touch_distance = 0.002;
  settings.release_distance = 0.005;
  ContactDetector detector(flat_ground(), {right_foot()}, settings);
  detector.update({ankle_at(0, 0, 0.105 + 0.003)});
  EXPECT_EQ(detector.touching(0), 0);          // not yet: 3 mm > touch distance
  detector.update({ankle_at(0, 0, 0.105 + 0.0015)});
  EXPECT_EQ(detector.touching(0), 4);
  detector.update({ankle_at(0, 0, 0.105 + 0.004)});
  EXPECT_EQ(detector.touching(0), 4);          // held: 4 mm < release distance
  detector.update({ankle_at(0, 0, 0.105 + 0.006)});
  EXPECT_EQ(detector.touching(0), 0);          // released
}

// What a runtime swap hands over: a replacement given the touching set goes on holding the
// contact in the hysteresis band, where a fresh one would not see it.
TEST(ContactDetector, HandedOverTouchingSetKeepsTheHysteresis) {
  DetectorSettings settings;
  settings.touch_distance = 0.002;
  settings.release_distance = 0.005;
  ContactDetector detector(flat_ground(), {right_foot()}, settings);
  detector.update({ankle_at(0, 0, 0.105 + 0.0015)});
  ASSERT_EQ(detector.touching(0), 4);
  ContactDetector fresh(flat_ground(), {right_foot()}, settings);
  ContactDetector replacement(flat_ground(), {right_foot()}, settings);
  replacement.set_touching(detector.touching_points(), detector.touching_edge_ends());
  for (ContactDetector* d : {&detector, &fresh, &replacement}) d->update({ankle_at(0, 0, 0.105 + 0.004)});
  EXPECT_EQ(detector.touching(0), 4);
  EXPECT_EQ(replacement.touching(0), 4);
  EXPECT_EQ(fresh.touching(0), 0);
  EXPECT_THROW(replacement.set_touching({1, 0}, {}), std::invalid_argument);
}

TEST(ContactDetector, BadSettingsAreRejected) {
  DetectorSettings settings;
  settings.release_distance = 0.001;   // below touch_distance
  EXPECT_THROW(ContactDetector(flat_ground(), {right_foot()}, settings), std::invalid_argument);
  EXPECT_THROW(ContactDetector(flat_ground(), {Foot{"empty", {}}}), std::invalid_argument);
  ContactDetector detector(flat_ground(), {right_foot()});
  EXPECT_THROW(detector.update({}), std::invalid_argument);
  // A non-finite foot pose (a NaN robot state) is refused, naming the foot, before any query.
  Eigen::Isometry3d nan_pose = Eigen::Isometry3d::Identity();
  nan_pose.translation().x() = std::numeric_limits<double>::quiet_NaN();
  try {
    detector.update({nan_pose});
    ADD_FAILURE() << "a NaN pose was queried";
  } catch (const std::invalid_argument& error) {
    EXPECT_NE(std::string(error.what()).find("non-finite pose of foot '" + right_foot().body + "'"), std::string::npos)
        << error.what();
  }
  EXPECT_TRUE(detector.contacts().empty());
}

namespace {
// Signed distance from a point to an oriented box, in closed form (the test's own oracle).
double signed_distance_to_box(const Eigen::Vector3d& point, const sim::TerrainBox& box) {
  const Eigen::Vector3d q = box.orientation.conjugate() * (point - box.position);
  const Eigen::Vector3d excess = q.cwiseAbs() - box.size / 2;
  if ((excess.array() <= 0).all()) return excess.maxCoeff();   // inside: minus the depth
  return excess.cwiseMax(Eigen::Vector3d::Zero()).norm();
}
}  // namespace

// The detector skips obstacles whose bounding box is farther than the nearest solid found so
// far; its distances must stay those of every solid: checked on 40 cluttered scenes (rotated,
// overlapping boxes) against the closed-form distance to the ground and to each box.
TEST(ContactDetector, DistancesAreTheNearestOfAllSolidsInClutteredScenes) {
  std::srand(7);
  auto uniform = [](double lo, double hi) { return lo + (hi - lo) * std::rand() / RAND_MAX; };
  double worst_outside = 0.0, worst_inside = 0.0;
  int inside = 0, outside = 0;
  for (int trial = 0; trial < 40; ++trial) {
    sim::Scene scene = flat_ground();
    for (int b = 0; b < 15; ++b) {
      sim::TerrainBox box;
      box.size = Eigen::Vector3d(uniform(0.02, 0.3), uniform(0.02, 0.3), uniform(0.004, 0.06));
      box.orientation = Eigen::Quaterniond(Eigen::AngleAxisd(uniform(-3, 3), Eigen::Vector3d::UnitZ()) *
                                           Eigen::AngleAxisd(uniform(-0.3, 0.3), Eigen::Vector3d::UnitX()));
      box.position = Eigen::Vector3d(uniform(-0.4, 0.4), uniform(-0.4, 0.4), box.size.z() / 2);
      scene.boxes.push_back(box);
    }
    ContactDetector detector(scene, {right_foot(), right_foot()});
    for (int pose = 0; pose < 10; ++pose) {
      const std::vector<Eigen::Isometry3d> feet = {
          ankle_at(uniform(-0.4, 0.4), uniform(-0.4, 0.4), 0.105 + uniform(-0.01, 0.08),
                   uniform(-0.3, 0.3), uniform(-0.3, 0.3)),
          ankle_at(uniform(-0.4, 0.4), uniform(-0.4, 0.4), 0.105 + uniform(0.0, 0.03))};
      detector.update(feet);
      std::size_t index = 0;
      for (std::size_t f = 0; f < feet.size(); ++f)
        for (const auto& local : detector.feet()[f].sole_points) {
          const Eigen::Vector3d world = feet[f] * local;
          double expected = world.z() - scene.ground_height;
          for (const auto& box : scene.boxes)
            expected = std::min(expected, signed_distance_to_box(world, box));
          const double error = std::abs(detector.distances()[index++] - expected);
          if (expected < 0) {
            worst_inside = std::max(worst_inside, error);
            ++inside;
          } else {
            worst_outside = std::max(worst_outside, error);
            ++outside;
          }
        }
    }
  }
  EXPECT_GT(inside, 50);
  EXPECT_GT(outside, 500);
  EXPECT_LT(worst_outside, 1e-9);
  EXPECT_LT(worst_inside, 1e-6);
  std::printf("points outside %d (worst error %.2e m), inside %d (worst %.2e m)\n", outside,
              worst_outside, inside, worst_inside);
}
