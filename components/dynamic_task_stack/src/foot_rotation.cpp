#include "foothold/stack/foot_rotation.hpp"

#include <algorithm>
#include <cmath>

namespace foothold::stack {

SoleGeometry SoleGeometry::rectangle(double front, double back, double left, double right) {
  // Counter-clockwise seen from above: front-right, front-left, back-left, back-right.
  return SoleGeometry{{Eigen::Vector2d(front, right), Eigen::Vector2d(front, left),
                       Eigen::Vector2d(back, left), Eigen::Vector2d(back, right)}};
}

SoleGeometry SoleGeometry::hrp2_right() { return rectangle(0.11, -0.08, 0.07, -0.045); }
SoleGeometry SoleGeometry::hrp2_left() { return rectangle(0.11, -0.08, 0.045, -0.07); }

const char* to_string(ContactCase contact_case) {
  switch (contact_case) {
    case ContactCase::none: return "none";
    case ContactCase::one_point: return "one point";
    case ContactCase::two_points_1_3: return "two points (1-3)";
    case ContactCase::two_points_2_2: return "two points (2-2)";
    case ContactCase::support: return "support";
  }
  return "?";
}

int ExtremeSelection::count() const {
  return static_cast<int>(std::count(bring_down.begin(), bring_down.end(), true));
}

namespace {
double cross(const Eigen::Vector2d& a, const Eigen::Vector2d& b) { return a.x() * b.y() - a.y() * b.x(); }
}  // namespace

double triangle_area(const Eigen::Vector2d& a, const Eigen::Vector2d& b, const Eigen::Vector2d& c) {
  return 0.5 * std::fabs(cross(a - b, a - c));
}

double convex_area(std::vector<Eigen::Vector2d> points) {
  if (points.size() < 3) return 0.0;
  // Monotone chain hull, then the shoelace formula.
  std::sort(points.begin(), points.end(), [](const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
    return a.x() < b.x() || (a.x() == b.x() && a.y() < b.y());
  });
  std::vector<Eigen::Vector2d> hull(2 * points.size());
  std::size_t k = 0;
  for (const auto& p : points) {
    while (k >= 2 && cross(hull[k - 1] - hull[k - 2], p - hull[k - 2]) <= 0) --k;
    hull[k++] = p;
  }
  for (std::size_t i = points.size() - 1, lower = k + 1; i-- > 0;) {
    while (k >= lower && cross(hull[k - 1] - hull[k - 2], points[i] - hull[k - 2]) <= 0) --k;
    hull[k++] = points[i];
  }
  hull.resize(k - 1);
  double twice = 0.0;
  for (std::size_t i = 0; i < hull.size(); ++i) twice += cross(hull[i], hull[(i + 1) % hull.size()]);
  return 0.5 * std::fabs(twice);
}

int side_of_line(const Eigen::Vector2d& c1, const Eigen::Vector2d& c2, const Eigen::Vector2d& p,
                 double tolerance) {
  // Eq. 26 rotates v = c1 - c2 onto an axis and reads the sign of the angle of p - c2; the
  // sign of the cross product is the same test without trigonometry. The tolerance is a
  // distance to the line.
  const Eigen::Vector2d v = c1 - c2;
  const double length = v.norm();
  const double signed_distance = length > 0 ? cross(v, p - c2) / length : 0.0;
  if (std::fabs(signed_distance) <= tolerance) return 0;
  return signed_distance > 0 ? 1 : -1;
}

ExtremeSelection select_extremes(const SoleGeometry& sole,
                                 const std::vector<Eigen::Vector2d>& contacts,
                                 double merge_distance, double min_support_area) {
  // Distinct contact points only (a detector may report one touch from two sole samples).
  std::vector<Eigen::Vector2d> distinct;
  for (const auto& c : contacts) {
    bool known = false;
    for (const auto& d : distinct) known = known || (c - d).norm() < merge_distance;
    if (!known) distinct.push_back(c);
  }
  ExtremeSelection selection;
  const auto& e = sole.extremes;
  if (distinct.empty()) return selection;
  if (distinct.size() >= 3) {
    if (convex_area(distinct) >= min_support_area) {
      selection.contact_case = ContactCase::support;
      return selection;
    }
    // Three or more points on (nearly) one line, e.g. a row of sole samples along an obstacle
    // edge: the foot still rotates about that line; keep its two farthest points.
    std::size_t a = 0, b = 1;
    for (std::size_t i = 0; i < distinct.size(); ++i)
      for (std::size_t j = i + 1; j < distinct.size(); ++j)
        if ((distinct[i] - distinct[j]).norm() > (distinct[a] - distinct[b]).norm()) a = i, b = j;
    distinct = {distinct[a], distinct[b]};
  }
  if (distinct.size() == 1) {
    // Eq. 25: the consecutive pair forming the largest triangle with the contact is farthest.
    selection.contact_case = ContactCase::one_point;
    int best = 0;
    double best_area = -1.0;
    for (int i = 0; i < 4; ++i) {
      const double area = triangle_area(distinct[0], e[static_cast<std::size_t>(i)],
                                        e[static_cast<std::size_t>((i + 1) % 4)]);
      if (area > best_area) {
        best_area = area;
        best = i;
      }
    }
    selection.bring_down[static_cast<std::size_t>(best)] = true;
    selection.bring_down[static_cast<std::size_t>((best + 1) % 4)] = true;
    return selection;
  }
  // Eq. 26: which side of the contact line each extreme is on.
  const Eigen::Vector2d& c1 = distinct[0];
  const Eigen::Vector2d& c2 = distinct[1];
  std::array<int, 4> side{};
  int positive = 0, negative = 0;
  for (std::size_t i = 0; i < 4; ++i) {
    side[i] = side_of_line(c1, c2, e[i]);
    positive += side[i] > 0;
    negative += side[i] < 0;
  }
  if (positive == 0 || negative == 0) {
    // The contact line runs along an edge (all extremes on one side or on the line): the
    // extremes off the line go down, as in the 1-3 case.
    selection.contact_case = ContactCase::two_points_1_3;
    for (std::size_t i = 0; i < 4; ++i) selection.bring_down[i] = side[i] != 0;
    return selection;
  }
  if (positive != negative) {
    // 1-3 (or 1-2 with an extreme on the line): the larger group goes down.
    selection.contact_case = ContactCase::two_points_1_3;
    const int down = positive > negative ? 1 : -1;
    for (std::size_t i = 0; i < 4; ++i) selection.bring_down[i] = side[i] == down;
    return selection;
  }
  // 2-2: the side whose quadrilateral (contacts + its extremes) is larger is farther.
  selection.contact_case = ContactCase::two_points_2_2;
  std::vector<Eigen::Vector2d> quad_positive = {c1, c2}, quad_negative = {c1, c2};
  for (std::size_t i = 0; i < 4; ++i) (side[i] > 0 ? quad_positive : quad_negative).push_back(e[i]);
  const int down = convex_area(quad_positive) >= convex_area(quad_negative) ? 1 : -1;
  for (std::size_t i = 0; i < 4; ++i) selection.bring_down[i] = side[i] == down;
  return selection;
}

int closest_selected_extreme(const SoleGeometry& sole, const ExtremeSelection& selection,
                             const Eigen::Vector2d& new_contact) {
  int closest = -1;
  double best = 0.0;
  for (int i = 0; i < 4; ++i) {
    if (!selection.bring_down[static_cast<std::size_t>(i)]) continue;
    const double d = (sole.extremes[static_cast<std::size_t>(i)] - new_contact).norm();
    if (closest < 0 || d < best) {
      closest = i;
      best = d;
    }
  }
  return closest;
}

}  // namespace foothold::stack
