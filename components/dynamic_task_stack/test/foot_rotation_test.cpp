// Section IV-D with synthetic feet: the one-contact rule (eq. 25, Fig. 3) and the two-contact
// line-side rule (eq. 26, Fig. 4a/4b).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "foothold/stack/foot_rotation.hpp"

using namespace foothold::stack;
using Eigen::Vector2d;

namespace {
// HRP-2's right sole, counter-clockwise: 0 front-right, 1 front-left, 2 back-left, 3 back-right.
const SoleGeometry kSole = SoleGeometry::hrp2_right();
enum { FR = 0, FL = 1, BL = 2, BR = 3 };

std::array<bool, 4> only(std::initializer_list<int> extremes) {
  std::array<bool, 4> set{false, false, false, false};
  for (int e : extremes) set[static_cast<std::size_t>(e)] = true;
  return set;
}
}  // namespace

TEST(FootRotation, GeometryPrimitives) {
  EXPECT_DOUBLE_EQ(triangle_area({0, 0}, {1, 0}, {0, 1}), 0.5);
  EXPECT_DOUBLE_EQ(convex_area({{0, 0}, {2, 0}, {2, 1}, {0, 1}, {1, 0.5}}), 2.0);   // inner point ignored
  EXPECT_DOUBLE_EQ(convex_area({{0, 0}, {1, 1}}), 0.0);
  // Hull: counter-clockwise from the lowest-x point, inner and collinear points dropped.
  const auto hull = convex_hull({{2, 1}, {1, 0.5}, {0, 0}, {1, 0}, {2, 0}, {0, 1}});
  ASSERT_EQ(hull.size(), 4u);
  EXPECT_EQ(hull[0], Vector2d(0, 0));
  EXPECT_EQ(hull[1], Vector2d(2, 0));
  EXPECT_EQ(hull[2], Vector2d(2, 1));
  EXPECT_EQ(hull[3], Vector2d(0, 1));
  // Depth inside: distance to the nearest edge, negative outside.
  const std::vector<Vector2d> box = {{0, 0}, {2, 0}, {2, 1}, {0, 1}};
  EXPECT_DOUBLE_EQ(depth_inside(box, {1, 0.5}), 0.5);
  EXPECT_DOUBLE_EQ(depth_inside(box, {1.8, 0.5}), 0.2);
  EXPECT_DOUBLE_EQ(depth_inside(box, {3, 0.5}), -1.0);
  EXPECT_EQ(depth_inside({{0, 0}, {1, 1}, {2, 2}}, {0, 1}), -std::numeric_limits<double>::infinity());
  EXPECT_EQ(side_of_line({0, 1}, {0, 0}, {-1, 0.5}), 1);    // v = (0, 1): left is -x
  EXPECT_EQ(side_of_line({0, 1}, {0, 0}, {1, 0.5}), -1);
  EXPECT_EQ(side_of_line({0, 1}, {0, 0}, {0, 3}), 0);
  // Same verdict as eq. 26 read literally: rotate by -atan2(vy, vx), the sign of atan2.
  const Vector2d c1(0.03, 0.05), c2(-0.02, -0.01);
  for (const auto& p : kSole.extremes) {
    const Vector2d v = c1 - c2, vi = p - c2;
    const double theta = std::atan2(v.y(), v.x());
    const double x = vi.x() * std::cos(-theta) - vi.y() * std::sin(-theta);
    const double y = vi.x() * std::sin(-theta) + vi.y() * std::cos(-theta);
    EXPECT_EQ(side_of_line(c1, c2, p), std::atan2(y, x) > 0 ? 1 : -1);
  }
}

TEST(FootRotation, NoContactAndSupport) {
  EXPECT_EQ(select_extremes(kSole, {}).contact_case, ContactCase::none);
  const auto three = select_extremes(kSole, {{0.1, 0.0}, {-0.07, 0.06}, {-0.07, -0.04}});
  EXPECT_EQ(three.contact_case, ContactCase::support);
  EXPECT_EQ(three.count(), 0);
}

TEST(FootRotation, OneContactBringsTheFartherPairDown) {
  // Fig. 3: a contact under the front of the sole: the back pair is the farther one.
  auto front = select_extremes(kSole, {{0.10, 0.01}});
  EXPECT_EQ(front.contact_case, ContactCase::one_point);
  EXPECT_EQ(front.bring_down, only({BL, BR}));
  // Under the left edge: the right pair goes down; under the back-right corner: the front
  // pair (largest triangle) goes down.
  EXPECT_EQ(select_extremes(kSole, {{0.01, 0.065}}).bring_down, only({FR, BR}));
  EXPECT_EQ(select_extremes(kSole, {{-0.075, -0.04}}).bring_down, only({FR, FL}));
  // Two reports of one touch count as one contact.
  EXPECT_EQ(select_extremes(kSole, {{0.10, 0.01}, {0.1002, 0.0101}}).contact_case,
            ContactCase::one_point);
}

TEST(FootRotation, TwoContactsOneThreeBringsTheThreeDown) {
  // Fig. 4a: the contact line cuts off the front-left corner.
  const auto corner = select_extremes(kSole, {{0.11, 0.03}, {0.07, 0.07}});
  EXPECT_EQ(corner.contact_case, ContactCase::two_points_1_3);
  EXPECT_EQ(corner.bring_down, only({FR, BL, BR}));
  // Order of the contacts does not matter.
  EXPECT_EQ(select_extremes(kSole, {{0.07, 0.07}, {0.11, 0.03}}).bring_down, only({FR, BL, BR}));
}

TEST(FootRotation, TwoContactsTwoTwoBringsTheLargerSideDown) {
  // Fig. 4b: a line across the sole near its back: the front quadrilateral is larger.
  const auto back_line = select_extremes(kSole, {{-0.04, -0.045}, {-0.03, 0.07}});
  EXPECT_EQ(back_line.contact_case, ContactCase::two_points_2_2);
  EXPECT_EQ(back_line.bring_down, only({FR, FL}));
  // Near the front: the back pair goes down.
  EXPECT_EQ(select_extremes(kSole, {{0.08, -0.045}, {0.07, 0.07}}).bring_down, only({BL, BR}));
  // Lengthwise near the left edge: the right pair goes down.
  EXPECT_EQ(select_extremes(kSole, {{0.09, 0.05}, {-0.06, 0.055}}).bring_down, only({FR, BR}));
}

TEST(FootRotation, ASupportMustHoldThePointBelowTheAnkle) {
  // Three corners whose triangle misses the sole's centre (0, 0) by about 3 mm: a support by
  // area alone (the paper's rule), not once it must hold the centre.
  const std::vector<Vector2d> triangle = {kSole.extremes[FL], kSole.extremes[BL], kSole.extremes[BR]};
  ASSERT_LT(depth_inside(triangle, kSole.center), 0.0);
  EXPECT_EQ(select_extremes(kSole, triangle).contact_case, ContactCase::support);
  const auto tip = select_extremes(kSole, triangle, 1e-3, 1e-3, 0.0);
  EXPECT_EQ(tip.contact_case, ContactCase::patch);
  // It tips over the diagonal FL-BR, towards the centre: FR is the one extreme beyond it.
  EXPECT_EQ(tip.bring_down, only({FR}));
  EXPECT_EQ(std::min(tip.pivots[0], tip.pivots[1]), 0);   // triangle[0] = FL
  EXPECT_EQ(std::max(tip.pivots[0], tip.pivots[1]), 2);   // triangle[2] = BR
  // The other diagonal's triangle holds the centre 18 mm inside: a support.
  const std::vector<Vector2d> other = {kSole.extremes[BL], kSole.extremes[BR], kSole.extremes[FR]};
  EXPECT_GT(depth_inside(other, kSole.center), 0.015);
  EXPECT_EQ(select_extremes(kSole, other, 1e-3, 1e-3, 0.0).contact_case, ContactCase::support);
}

TEST(FootRotation, APatchOffTheCentreTipsOverTheEdgeFacingTheCentre) {
  // The front of the sole on a box whose edge crosses the sole at x = 0.03: the heel pair goes
  // down, about the two points on that edge.
  const std::vector<Vector2d> front = {{0.11, -0.045}, {0.11, 0.07}, {0.03, 0.07}, {0.03, -0.045}};
  const auto tip = select_extremes(kSole, front, 1e-3, 1e-3, 0.0);
  EXPECT_EQ(tip.contact_case, ContactCase::patch);
  EXPECT_EQ(tip.bring_down, only({BL, BR}));
  EXPECT_EQ(std::min(tip.pivots[0], tip.pivots[1]), 2);
  EXPECT_EQ(std::max(tip.pivots[0], tip.pivots[1]), 3);
  // Measured in a walk (obstacle seed 11, left foot on a box corner): the patch's two farthest
  // points are a diagonal, whose eq. 26 side test pushes a corner resting on the box; the edge
  // facing the centre is (0.010, -0.070)-(0.081, 0.041), beyond which lie only the heel pair.
  const SoleGeometry left = SoleGeometry::hrp2_left();
  const std::vector<Vector2d> corner = {{0.110, -0.070}, {0.110, 0.024}, {0.010, -0.070}, {0.081, 0.041}};
  const auto left_tip = select_extremes(left, corner, 1e-3, 1e-3, 0.0);
  EXPECT_EQ(left_tip.contact_case, ContactCase::patch);
  EXPECT_EQ(left_tip.bring_down, only({BL, BR}));
  EXPECT_EQ(std::min(left_tip.pivots[0], left_tip.pivots[1]), 2);
  EXPECT_EQ(std::max(left_tip.pivots[0], left_tip.pivots[1]), 3);
  // The centre inside the patch but shallower than min_center_depth (5 mm < 1 cm): the patch
  // is x in [-0.005, 0.11]; it tips over its back edge, the heel pair goes down.
  const std::vector<Vector2d> shallow = {{0.11, -0.045}, {0.11, 0.07}, {-0.005, 0.07}, {-0.005, -0.045}};
  const auto back = select_extremes(kSole, shallow, 1e-3, 1e-3, 0.01);
  EXPECT_EQ(back.contact_case, ContactCase::patch);
  EXPECT_EQ(back.bring_down, only({BL, BR}));
  EXPECT_EQ(std::min(back.pivots[0], back.pivots[1]), 2);
  EXPECT_EQ(std::max(back.pivots[0], back.pivots[1]), 3);
  // The centre exactly on the patch's edge (depth 0 < 1e-9 margin asked): still the heel pair.
  const std::vector<Vector2d> on_edge = {{0.11, -0.045}, {0.11, 0.07}, {0.0, 0.07}, {0.0, -0.045}};
  EXPECT_EQ(select_extremes(kSole, on_edge, 1e-3, 1e-3, 1e-9).bring_down, only({BL, BR}));
  // One and two points keep the paper's rules, and name the points they rotate about.
  const auto one = select_extremes(kSole, {{0.10, 0.01}}, 1e-3, 1e-3, 0.0);
  EXPECT_EQ(one.contact_case, ContactCase::one_point);
  EXPECT_EQ(one.pivots, (std::array<int, 2>{0, -1}));
  const auto two = select_extremes(kSole, {{0.11, 0.03}, {0.07, 0.07}}, 1e-3, 1e-3, 0.0);
  EXPECT_EQ(two.contact_case, ContactCase::two_points_1_3);
  EXPECT_EQ(two.pivots, (std::array<int, 2>{0, 1}));
}

TEST(FootRotation, ANewContactRemovesTheClosestExtremeTask) {
  const auto selection = select_extremes(kSole, {{0.10, 0.01}});   // back pair going down
  EXPECT_EQ(closest_selected_extreme(kSole, selection, {-0.07, 0.06}), BL);
  EXPECT_EQ(closest_selected_extreme(kSole, selection, {-0.06, -0.03}), BR);
  EXPECT_EQ(closest_selected_extreme(kSole, ExtremeSelection{}, {0, 0}), -1);
}

TEST(FootRotation, LeftSoleIsTheMirrorOfTheRightOne) {
  const SoleGeometry left = SoleGeometry::hrp2_left();
  for (std::size_t i = 0; i < 4; ++i) {
    EXPECT_DOUBLE_EQ(left.extremes[i].x(), kSole.extremes[i].x());
  }
  EXPECT_DOUBLE_EQ(left.extremes[FL].y(), 0.045);
  EXPECT_DOUBLE_EQ(left.extremes[FR].y(), -0.07);
}
