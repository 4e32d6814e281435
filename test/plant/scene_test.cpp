// Scene files: the shipped scenes load; malformed ones are rejected with file:line.
#include <gtest/gtest.h>

#include <array>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <thread>
#include <cstdlib>

#include "foothold/sim/scene.hpp"
#include "foothold/sim/terrain.hpp"

using foothold::sim::parse_scene;
using foothold::sim::SceneError;

namespace {
std::string source(const std::string& relative) { return std::string(FOOTHOLD_SOURCE_DIR) + "/" + relative; }

/// The message of the SceneError thrown by parsing `xml`, or "" when none is thrown.
std::string error_of(const std::string& xml) {
  try {
    parse_scene(xml, "bad.xml");
  } catch (const SceneError& e) {
    return e.what();
  }
  return "";
}
}  // namespace

TEST(Scene, ShippedScenesLoad) {
  const auto flat = foothold::sim::load_scene(source("sim/scenes/flat.xml"));
  EXPECT_TRUE(flat.has_ground);
  EXPECT_EQ(flat.boxes.size(), 0u);
  const auto rough = foothold::sim::load_scene(source("sim/scenes/random_obstacles.xml"));
  ASSERT_EQ(rough.boxes.size(), 12u);
  for (const auto& box : rough.boxes) {
    // Lower than a 5 cm step, resting on the ground, inside the corridor ahead of the robot.
    EXPECT_LT(box.size.z(), 0.05) << box.name;
    EXPECT_NEAR(box.position.z(), box.size.z() / 2, 1e-12) << box.name;
    EXPECT_GT(box.position.x(), 0.3);
    EXPECT_LT(box.position.x(), 2.3);
    EXPECT_LT(std::abs(box.position.y()), 0.3);
  }
}

TEST(Scene, RandomObstaclesAreReproducibleFromTheSeed) {
  const std::string xml =
      "<scene><ground/><random_obstacles count='5' area='0 0 1 1' footprint='0.1 0.2' "
      "height='0.01 0.02' seed='%'/></scene>";
  auto with_seed = [&](const std::string& seed) {
    std::string text = xml;
    text.replace(text.find('%'), 1, seed);
    return parse_scene(text, "seeded.xml");
  };
  const auto a = with_seed("7"), b = with_seed("7"), c = with_seed("8");
  for (std::size_t i = 0; i < 5; ++i) {
    EXPECT_EQ(a.boxes[i].position, b.boxes[i].position);
    EXPECT_EQ(a.boxes[i].size, b.boxes[i].size);
  }
  EXPECT_NE(a.boxes[0].position, c.boxes[0].position);
}

// A seed override (scene_seed) replaces the file's seed; tilted tops keep the untilted
// course's positions and heights, their normals lean by the drawn roll and pitch.
TEST(Scene, SeedOverrideAndTiltedTops) {
  const std::string flat_tops =
      "<scene><ground/><random_obstacles count='20' area='0 0 1 1' footprint='0.1 0.2' "
      "height='0.01 0.02' seed='3'/></scene>";
  std::string tilted_tops = flat_tops;
  tilted_tops.replace(tilted_tops.find("seed="), 0, "tilt='0.12 0.2' ");
  const auto flat = parse_scene(flat_tops, "flat.xml");
  const auto tilted = parse_scene(tilted_tops, "tilted.xml");
  const auto other = parse_scene(flat_tops, "flat.xml", foothold::sim::SceneOverrides{4});
  EXPECT_NE(flat.boxes[0].position, other.boxes[0].position);
  EXPECT_EQ(parse_scene(flat_tops, "flat.xml", foothold::sim::SceneOverrides{3}).boxes[0].position, flat.boxes[0].position);
  for (std::size_t i = 0; i < flat.boxes.size(); ++i) {
    const foothold::sim::TerrainBox& f = flat.boxes[i];
    const foothold::sim::TerrainBox& t = tilted.boxes[i];
    const Eigen::Vector3d top_centre = t.position + t.orientation * Eigen::Vector3d(0, 0, t.size.z() / 2);
    EXPECT_NEAR(top_centre.x(), f.position.x(), 1e-12);
    EXPECT_NEAR(top_centre.y(), f.position.y(), 1e-12);
    EXPECT_NEAR(top_centre.z(), f.size.z(), 1e-12) << "the top's centre is at the drawn height";
    const Eigen::Vector3d normal = t.orientation * Eigen::Vector3d::UnitZ();
    const double lean = std::acos(normal.z());
    EXPECT_GE(lean, 0.12 - 1e-9);
    EXPECT_LE(lean, std::hypot(0.2, 0.2) + 1e-3);
    // The box reaches below the ground under its whole top.
    for (double sx : {-0.5, 0.5})
      for (double sy : {-0.5, 0.5}) {
        const Eigen::Vector3d bottom = t.position + t.orientation * Eigen::Vector3d(sx * t.size.x(), sy * t.size.y(), -t.size.z() / 2);
        EXPECT_LT(bottom.z(), 0.0);
      }
  }
  EXPECT_THROW(parse_scene(flat_tops.substr(0, flat_tops.find("seed=")) + "tilt='0.3 0.1' seed='3'/></scene>", "bad.xml"),
               SceneError);
}

TEST(Scene, BoxesRampsAndOrientations) {
  const auto scene = parse_scene(
      "<scene name='s'>\n<ground height='0.1' friction='0.5'/>\n"
      "<box name='b' position='1 0 0.05' size='0.2 0.2 0.1' quaternion='2 0 0 0'/>\n"
      "<ramp name='r' start='2 0 0.1' length='1' width='1' slope='0.2' thickness='0.05'/>\n</scene>",
      "s.xml");
  EXPECT_DOUBLE_EQ(scene.ground_height, 0.1);
  EXPECT_DOUBLE_EQ(scene.ground_friction, 0.5);
  ASSERT_EQ(scene.boxes.size(), 2u);
  EXPECT_NEAR(scene.boxes[0].orientation.w(), 1.0, 1e-12);
  EXPECT_EQ(scene.boxes[1].line, 4);
  // The ramp's top face starts at `start` and rises by sin(slope) per metre of slope.
  foothold::sim::Terrain terrain(scene);
  const double x = 2.0 + 0.5 * std::cos(0.2);
  const auto q = terrain.query({x, 0.0, 0.1 + 0.5 * std::sin(0.2) + 0.001});
  EXPECT_EQ(q.primitive, 2);
  EXPECT_NEAR(q.distance, 0.001 * std::cos(0.2), 1e-9);
  EXPECT_NEAR(q.normal.z(), std::cos(0.2), 1e-9);
}

TEST(Scene, PointAgainstABox) {
  foothold::sim::Scene scene;
  foothold::sim::TerrainBox box;
  box.size = {1, 1, 1};
  scene.boxes.push_back(box);
  foothold::sim::Terrain terrain(scene);
  auto q = terrain.query({0.1, 0.0, 0.45});      // inside, nearest the top face
  EXPECT_NEAR(q.distance, -0.05, 1e-12);
  EXPECT_NEAR(q.normal.z(), 1.0, 1e-12);
  q = terrain.query({0.1, 0.0, -0.45});          // deep inside, nearest the bottom face: the
  EXPECT_NEAR(q.distance, -0.4, 1e-12);           // bottom never pushes; the nearest other
  EXPECT_NEAR(q.normal.x(), 1.0, 1e-12);          // face (+x, 0.4 away) does
  q = terrain.query({0.8, 0.0, 0.9});            // outside, nearest the top edge
  EXPECT_NEAR(q.distance, std::hypot(0.3, 0.4), 1e-12);
  EXPECT_NEAR(q.normal.x(), 0.6, 1e-12);
  EXPECT_NEAR(q.normal.z(), 0.8, 1e-12);
}

TEST(Scene, TopEdgesAreTheTopFaceOfEveryBoxThatLooksUp) {
  foothold::sim::Scene scene;
  foothold::sim::TerrainBox flat, on_its_side, steep;
  flat.position = {1, 0, 0.02};
  flat.size = {0.2, 0.1, 0.04};
  flat.orientation = Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitZ());
  on_its_side.position = {2, 0, 0.05};                // rolled a quarter turn: y is up
  on_its_side.size = {0.2, 0.1, 0.3};
  on_its_side.orientation = Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitX());
  steep.position = {3, 0, 0.2};                       // on a corner: every face 55 degrees off
  steep.size = {0.2, 0.2, 0.2};
  steep.orientation = Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d(1, 1, 1), Eigen::Vector3d::UnitZ());
  scene.boxes = {flat, on_its_side, steep};
  const foothold::sim::Terrain terrain(scene);
  const auto& edges = terrain.top_edges();
  ASSERT_EQ(edges.size(), 8u);
  double length[2] = {0, 0};
  for (const auto& e : edges) {
    ASSERT_TRUE(e.primitive == 1 || e.primitive == 2);
    const auto& box = scene.boxes[static_cast<std::size_t>(e.primitive - 1)];
    const double top = e.primitive == 1 ? 0.04 : 0.05 + 0.05;
    EXPECT_NEAR(e.a.z(), top, 1e-12);
    EXPECT_NEAR(e.b.z(), top, 1e-12);
    // Both ends are corners of the box: |coordinates in box axes| = half sizes.
    for (const Eigen::Vector3d& end : {e.a, e.b})
      EXPECT_NEAR(((box.orientation.inverse() * (end - box.position)).cwiseAbs() - box.size / 2).norm(), 0.0, 1e-12);
    length[e.primitive - 1] += (e.b - e.a).norm();
  }
  EXPECT_NEAR(length[0], 2 * (0.2 + 0.1), 1e-12);   // the perimeter of each top face
  EXPECT_NEAR(length[1], 2 * (0.2 + 0.3), 1e-12);
}

TEST(Scene, ASegmentIsClippedToWhereItIsOverAFaceBetweenTwoHeights) {
  using foothold::sim::clip_segment_over_face;
  double t0 = 0, t1 = 1;
  // Across the face (|x| <= 0.1, |y| <= 0.05) along x, 2 mm above it: the part over the face.
  ASSERT_TRUE(clip_segment_over_face({-0.2, 0.01, 0.002}, {0.4, 0, 0}, 0.1, 0.05, 0.0, 0.02, &t0, &t1));
  EXPECT_NEAR(t0, 0.25, 1e-12);
  EXPECT_NEAR(t1, 0.75, 1e-12);
  // Rising from 1 cm below to 1 cm above: only the part above z = 0.
  t0 = 0, t1 = 1;
  ASSERT_TRUE(clip_segment_over_face({-0.05, 0, -0.01}, {0.1, 0, 0.02}, 0.1, 0.05, 0.0, 0.02, &t0, &t1));
  EXPECT_NEAR(t0, 0.5, 1e-12);
  EXPECT_NEAR(t1, 1.0, 1e-12);
  // Beside the face, or entirely below it: nothing.
  t0 = 0, t1 = 1;
  EXPECT_FALSE(clip_segment_over_face({-0.2, 0.06, 0.002}, {0.4, 0, 0}, 0.1, 0.05, 0.0, 0.02, &t0, &t1));
  t0 = 0, t1 = 1;
  EXPECT_FALSE(clip_segment_over_face({-0.2, 0, -0.001}, {0.4, 0, 0}, 0.1, 0.05, 0.0, 0.02, &t0, &t1));
}

TEST(Scene, MalformedScenesNameFileAndLine) {
  struct Case { const char* xml; const char* expected; };
  const Case cases[] = {
      {"<scene>\n<ground height='x'/>\n</scene>", "bad.xml:2: attribute 'height' = \"x\""},
      {"<scene>\n<ground/>\n<ground/>\n</scene>", "bad.xml:3: second <ground>"},
      {"<scene>\n\n<wall/>\n</scene>", "bad.xml:3: unknown element <wall>"},
      {"<scene>\n<box position='0 0 0' size='1 1 1' colour='red'/>\n</scene>",
       "bad.xml:2: unknown attribute 'colour' of <box>"},
      {"<scene>\n<box position='0 0' size='1 1 1'/>\n</scene>", "bad.xml:2: attribute 'position' = \"0 0\" has 2"},
      {"<scene>\n<box position='0 0 0' size='1 0 1'/>\n</scene>", "bad.xml:2: attribute 'size': every edge"},
      {"<scene>\n<box position='0 0 0'/>\n</scene>", "bad.xml:2: <box> needs attribute 'size'"},
      {"<scene>\n<box position='0 0 0' size='1 1 1' rpy='0 0 0' quaternion='1 0 0 0'/>\n</scene>",
       "bad.xml:2: give either 'rpy' or 'quaternion'"},
      {"<scene>\n<box position='0 0 0' size='1 1 1' quaternion='0 0 0 0'/>\n</scene>",
       "bad.xml:2: quaternion"},
      {"<scene>\n<box name='a' position='0 0 0' size='1 1 1'/>\n<box name='a' position='0 0 0' size='1 1 1'/>\n</scene>",
       "bad.xml:3: duplicate name 'a'"},
      {"<scene>\n<ground friction='-1'/>\n</scene>", "bad.xml:2: friction"},
      {"<scene>\n<ground height='nan'/>\n</scene>", "bad.xml:2: attribute 'height'"},
      {"<scene>\n<ramp start='0 0 0' length='1' width='1' slope='2'/>\n</scene>", "bad.xml:2: slope"},
      {"<scene>\n<random_obstacles count='2.5' area='0 0 1 1' footprint='0.1 0.2' height='0.01 0.02' seed='1'/>\n</scene>",
       "bad.xml:2: count"},
      {"<scene>\n<random_obstacles count='2' area='1 0 0 1' footprint='0.1 0.2' height='0.01 0.02' seed='1'/>\n</scene>",
       "bad.xml:2: area"},
      {"<scene>\n<random_obstacles count='2' area='0 0 1 1' footprint='0.1 0.2' height='0.03 0.02' seed='1'/>\n</scene>",
       "bad.xml:2: height"},
      {"<world/>", "bad.xml:1: root element is <world>"},
      {"<scene>\n<ground>\n</scene>", "bad.xml:"},
      {"<scene>\n<ground>\n<box/>\n</ground>\n</scene>", "bad.xml:3: <ground> takes no child"},
  };
  for (const auto& c : cases) {
    const std::string message = error_of(c.xml);
    EXPECT_EQ(message.rfind(c.expected, 0), 0u) << "scene:\n" << c.xml << "\ngave: " << message;
  }
  EXPECT_NE(std::string(error_of("<scene>\n<ground>\n</scene>")).find("malformed XML"), std::string::npos);
}

TEST(Scene, MissingFileIsNamed) {
  try {
    foothold::sim::load_scene("/nonexistent/scene.xml");
    FAIL();
  } catch (const SceneError& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/scene.xml"), std::string::npos);
  }
}

// Terrain::query skips boxes whose bounding sphere is farther than the nearest primitive so
// far; its answer must stay the nearest of all: 20 cluttered scenes (rotated, overlapping
// boxes), 500 points each, against the ground and every box evaluated one by one.
TEST(Scene, TerrainQueryIsTheNearestOfAllPrimitives) {
  std::srand(11);
  auto uniform = [](double lo, double hi) { return lo + (hi - lo) * std::rand() / RAND_MAX; };
  int inside = 0;
  for (int trial = 0; trial < 20; ++trial) {
    foothold::sim::Scene scene;
    scene.has_ground = true;
    scene.ground_height = 0.01;
    for (int b = 0; b < 15; ++b) {
      foothold::sim::TerrainBox box;
      box.size = Eigen::Vector3d(uniform(0.02, 0.3), uniform(0.02, 0.3), uniform(0.004, 0.06));
      box.orientation = Eigen::Quaterniond(Eigen::AngleAxisd(uniform(-3, 3), Eigen::Vector3d::UnitZ()) *
                                           Eigen::AngleAxisd(uniform(-0.3, 0.3), Eigen::Vector3d::UnitY()));
      box.position = Eigen::Vector3d(uniform(-0.4, 0.4), uniform(-0.4, 0.4), box.size.z() / 2);
      box.friction = 0.5 + 0.01 * b;
      scene.boxes.push_back(box);
    }
    const foothold::sim::Terrain terrain(scene);
    for (int k = 0; k < 500; ++k) {
      const Eigen::Vector3d p(uniform(-0.5, 0.5), uniform(-0.5, 0.5), uniform(-0.01, 0.1));
      double distance = p.z() - scene.ground_height;
      Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();
      int primitive = 0;
      for (std::size_t b = 0; b < scene.boxes.size(); ++b) {
        const auto& box = scene.boxes[b];
        const Eigen::Matrix3d R = box.orientation.normalized().toRotationMatrix();
        Eigen::Vector3d n_box;
        const double d = foothold::sim::box_signed_distance(R.transpose() * (p - box.position), box.size / 2,
                                                            &n_box, R.transpose().col(2));
        if (d < distance) distance = d, normal = R * n_box, primitive = static_cast<int>(b) + 1;
      }
      const foothold::sim::TerrainQuery q = terrain.query(p);
      ASSERT_EQ(q.primitive, primitive) << "trial " << trial << " point " << k;
      EXPECT_EQ(q.distance, distance);
      EXPECT_EQ(q.normal, normal);
      inside += distance < 0;
    }
  }
  EXPECT_GT(inside, 500);
}

// A scene without ground: below the boxes there is nothing, and looking for the terrain
// under a point must say so at once (it used to march down forever: `foothold check` of a
// deployment with such a scene spun at 100 % CPU). A hang fails here within 10 s.
TEST(Scene, HeightBelowWithoutGroundEndsAndFindsTheBoxesThatAreThere) {
  foothold::sim::Scene scene;
  scene.has_ground = false;
  foothold::sim::TerrainBox box;
  box.position = Eigen::Vector3d(1.0, 0.0, 0.05);
  box.size = Eigen::Vector3d(0.2, 0.2, 0.1);
  scene.boxes.push_back(box);
  const foothold::sim::Terrain terrain(scene);
  std::atomic<bool> done{false};
  double beside = 0.0, on_top = 0.0, empty = 0.0;
  std::thread query([&] {
    beside = terrain.height_below(0.0, 0.0, 2.0);
    on_top = terrain.height_below(1.0, 0.0, 2.0);
    empty = foothold::sim::Terrain(foothold::sim::Scene{}).height_below(0.0, 0.0, 2.0);
    done = true;
  });
  for (int i = 0; i < 1000 && !done; ++i) std::this_thread::sleep_for(std::chrono::milliseconds(10));
  if (!done) {
    ADD_FAILURE() << "height_below did not return within 10 s";
    std::fflush(nullptr);
    std::_Exit(1);   // the query thread cannot be stopped
  }
  query.join();
  EXPECT_EQ(beside, -std::numeric_limits<double>::infinity());
  EXPECT_NEAR(on_top, 0.1, 1e-9);
  EXPECT_EQ(empty, -std::numeric_limits<double>::infinity());
}

// The terrain under a sole (the pattern generator's 3D footsteps): exact on a ramp and on
// level ground; an edge under the sole is flagged as unevenness; heights are exact ray casts.
TEST(Terrain, SoleSupportIsThePlaneOfARampAndFlagsAnEdge) {
  const auto scene = parse_scene(R"(<scene name="t"><ground height="0"/>
      <ramp name="up" start="1 0 0" length="1" width="1" slope="0.2" thickness="0.05"/>
      <box name="step" position="-1 0 0.04" size="0.4 1 0.08"/></scene>)",
                                 "t.xml");
  const foothold::sim::Terrain terrain(scene);
  const std::array<double, 4> sole{-0.08, 0.11, -0.045, 0.07};
  // Level ground: exactly 0 and exactly up.
  auto flat = terrain.sole_support(Eigen::Vector2d(0.0, 0.0), 0.3, sole);
  ASSERT_TRUE(flat.found);
  EXPECT_EQ(flat.height, 0.0);
  EXPECT_EQ(flat.normal, Eigen::Vector3d::UnitZ());
  EXPECT_EQ(flat.unevenness, 0.0);
  // On the ramp, turned by a yaw: its plane.
  const double x = 1.5;
  auto ramp = terrain.sole_support(Eigen::Vector2d(x, 0.1), 0.4, sole);
  ASSERT_TRUE(ramp.found);
  EXPECT_NEAR(ramp.height, (x - 1.0) * std::tan(0.2), 1e-9);
  EXPECT_NEAR(ramp.normal.x(), -std::sin(0.2), 1e-9);
  EXPECT_NEAR(ramp.normal.y(), 0.0, 1e-9);
  EXPECT_LT(ramp.unevenness, 1e-9);
  // Half over the step's edge (x = -0.8): 8 cm of gap under the sole's low side.
  auto edge = terrain.sole_support(Eigen::Vector2d(-0.8, 0.0), 0.0, sole);
  ASSERT_TRUE(edge.found);
  EXPECT_NEAR(edge.highest, 0.08, 1e-12);
  EXPECT_EQ(edge.lowest, 0.0);
  EXPECT_GT(edge.unevenness, 0.02);
  // Heights: the ramp's top exactly, a point inside a box gives where the ray starts.
  EXPECT_NEAR(terrain.height_below(1.5, 0.0, 2.0), 0.5 * std::tan(0.2), 1e-12);
  EXPECT_EQ(terrain.height_below(-1.0, 0.0, 2.0), 0.08);
  EXPECT_EQ(terrain.height_below(-1.0, 0.0, 0.05), 0.05);
  EXPECT_EQ(terrain.height_below(5.0, 0.0, 2.0), 0.0);
}
