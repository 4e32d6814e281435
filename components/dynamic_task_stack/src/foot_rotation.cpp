#include "foothold/stack/foot_rotation.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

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
    case ContactCase::patch: return "patch off the centre";
    case ContactCase::support: return "support";
  }
  return "?";
}

int ExtremeSelection::count() const {
  return static_cast<int>(std::count(bring_down.begin(), bring_down.end(), true));
}

namespace {
double cross(const Eigen::Vector2d& a, const Eigen::Vector2d& b) { return a.x() * b.y() - a.y() * b.x(); }

// The IV-D classification of a landing foot runs at every tick and must not allocate: its
// point lists live on the stack. A foot holds at most four points; kMaxContacts distinct
// contacts leave room for any detector set (a hull needs twice as many slots while built).
constexpr std::size_t kMaxContacts = 64;

template <class T>
class FixedList {
 public:
  std::size_t size() const { return size_; }
  bool empty() const { return size_ == 0; }
  void resize(std::size_t size) {
    if (size > items_.size())
      throw std::length_error("foot rotation: more than " + std::to_string(kMaxContacts) + " distinct contacts");
    size_ = size;
  }
  void push_back(const T& item) {
    resize(size_ + 1);
    items_[size_ - 1] = item;
  }
  T& operator[](std::size_t i) { return items_[i]; }
  const T& operator[](std::size_t i) const { return items_[i]; }
  T* begin() { return items_.data(); }
  T* end() { return items_.data() + size_; }
  const T* begin() const { return items_.data(); }
  const T* end() const { return items_.data() + size_; }

 private:
  std::array<T, 2 * kMaxContacts> items_{};
  std::size_t size_ = 0;
};

using PointList = FixedList<Eigen::Vector2d>;

// Monotone chain, counter-clockwise, collinear points dropped (any list type).
template <class Points>
Points hull_of(Points points) {
  if (points.size() < 3) return points;
  std::sort(points.begin(), points.end(), [](const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
    return a.x() < b.x() || (a.x() == b.x() && a.y() < b.y());
  });
  Points hull;
  hull.resize(2 * points.size());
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
  return hull;
}

template <class Points>
double area_of(Points points) {
  if (points.size() < 3) return 0.0;
  const Points hull = hull_of(std::move(points));
  double twice = 0.0;
  for (std::size_t i = 0; i < hull.size(); ++i) twice += cross(hull[i], hull[(i + 1) % hull.size()]);
  return 0.5 * std::fabs(twice);
}

template <class Points>
double depth_of(Points points, const Eigen::Vector2d& p) {
  const Points hull = hull_of(std::move(points));
  if (hull.size() < 3) return -std::numeric_limits<double>::infinity();
  // Counter-clockwise hull: p is inside by its smallest distance to an edge's line, measured
  // to the left of the edge.
  double depth = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < hull.size(); ++i) {
    const Eigen::Vector2d edge = hull[(i + 1) % hull.size()] - hull[i];
    const double length = edge.norm();
    if (length > 0.0) depth = std::min(depth, cross(edge, p - hull[i]) / length);
  }
  return depth;
}
}  // namespace

double triangle_area(const Eigen::Vector2d& a, const Eigen::Vector2d& b, const Eigen::Vector2d& c) {
  return 0.5 * std::fabs(cross(a - b, a - c));
}

std::vector<Eigen::Vector2d> convex_hull(std::vector<Eigen::Vector2d> points) { return hull_of(std::move(points)); }

double convex_area(std::vector<Eigen::Vector2d> points) { return area_of(std::move(points)); }

double depth_inside(std::vector<Eigen::Vector2d> points, const Eigen::Vector2d& p) {
  return depth_of(std::move(points), p);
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

namespace {

// The hull edge of a contact patch through which the ray from the patch's centroid towards
// the sole's centre leaves it: the line the foot tips over (the centre beyond it, or inside
// the patch but too shallow for a support).
ExtremeSelection tip_over_patch(const SoleGeometry& sole, const PointList& points, const FixedList<int>& index) {
  const PointList hull = hull_of(points);
  Eigen::Vector2d centroid = Eigen::Vector2d::Zero();
  for (const auto& p : hull) centroid += p;
  centroid /= static_cast<double>(hull.size());
  const Eigen::Vector2d towards = sole.center - centroid;
  std::size_t edge = hull.size();
  double first_exit = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < hull.size(); ++i) {
    // Counter-clockwise hull: outward normal (dy, -dx). The ray centroid + t towards meets an
    // edge it heads out of at t = outward.(a - centroid) / outward.towards; the smallest such
    // t is the edge it leaves through.
    const Eigen::Vector2d a = hull[i], b = hull[(i + 1) % hull.size()];
    const Eigen::Vector2d outward(b.y() - a.y(), a.x() - b.x());
    const double along = outward.dot(towards);
    if (along <= 0.0) continue;
    const double exit = outward.dot(a - centroid) / along;
    if (exit < first_exit) first_exit = exit, edge = i;
  }
  if (edge == hull.size()) {
    // The centre is the centroid itself: the edge nearest to it.
    double nearest = std::numeric_limits<double>::infinity();
    for (std::size_t i = 0; i < hull.size(); ++i) {
      const Eigen::Vector2d a = hull[i], d = hull[(i + 1) % hull.size()] - a;
      const double distance = std::fabs(cross(d, sole.center - a)) / d.norm();
      if (distance < nearest) nearest = distance, edge = i;
    }
  }
  const Eigen::Vector2d c1 = hull[edge], c2 = hull[(edge + 1) % hull.size()];
  ExtremeSelection selection;
  selection.contact_case = ContactCase::patch;
  // The extremes on the far side of that edge from the patch (the centroid is strictly inside
  // a hull with area, so its side is never 0; the centre may lie on the edge).
  const int patch_side = side_of_line(c1, c2, centroid);
  for (std::size_t i = 0; i < 4; ++i) selection.bring_down[i] = side_of_line(c1, c2, sole.extremes[i]) == -patch_side;
  for (std::size_t k = 0; k < points.size(); ++k) {
    if (points[k] == c1) selection.pivots[0] = index[k];
    if (points[k] == c2) selection.pivots[1] = index[k];
  }
  return selection;
}

}  // namespace

ExtremeSelection select_extremes(const SoleGeometry& sole,
                                 const std::vector<Eigen::Vector2d>& contacts,
                                 double merge_distance, double min_support_area,
                                 double min_center_depth) {
  // Distinct contact points only (a detector may report one touch from two sole samples);
  // index[k]: the contact that distinct[k] stands for.
  PointList distinct;
  FixedList<int> index;
  for (std::size_t i = 0; i < contacts.size(); ++i) {
    bool known = false;
    for (const auto& d : distinct) known = known || (contacts[i] - d).norm() < merge_distance;
    if (!known) {
      distinct.push_back(contacts[i]);
      index.push_back(static_cast<int>(i));
    }
  }
  ExtremeSelection selection;
  const auto& e = sole.extremes;
  if (distinct.empty()) return selection;
  if (distinct.size() >= 3) {
    if (area_of(distinct) >= min_support_area) {
      // Enough area for the paper's support, which must also hold the centre.
      if (depth_of(distinct, sole.center) >= min_center_depth) {
        selection.contact_case = ContactCase::support;
        return selection;
      }
      // A patch that misses the centre (the front of the sole on a box, the heel over the
      // drop): the foot tips over the patch's edge that faces the centre, so the extremes
      // beyond that edge go down and those over the patch stay.
      return tip_over_patch(sole, distinct, index);
    }
    // Three or more points on (nearly) one line, e.g. a row of sole samples along an obstacle
    // edge, or a patch too small for a support (a box corner under the sole): eq. 26 with
    // their two farthest points. (Tipping small patches over their edge facing the centre
    // instead was measured the same: 27 of 30 walks on seeds 31-60 either way; README.)
    std::size_t a = 0, b = 1;
    for (std::size_t i = 0; i < distinct.size(); ++i)
      for (std::size_t j = i + 1; j < distinct.size(); ++j)
        if ((distinct[i] - distinct[j]).norm() > (distinct[a] - distinct[b]).norm()) a = i, b = j;
    const Eigen::Vector2d da = distinct[a], db = distinct[b];
    const int ia = index[a], ib = index[b];
    distinct.resize(0);
    distinct.push_back(da);
    distinct.push_back(db);
    index.resize(0);
    index.push_back(ia);
    index.push_back(ib);
  }
  selection.pivots[0] = index[0];
  if (index.size() > 1) selection.pivots[1] = index[1];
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
  PointList quad_positive, quad_negative;
  for (PointList* quad : {&quad_positive, &quad_negative}) {
    quad->push_back(c1);
    quad->push_back(c2);
  }
  for (std::size_t i = 0; i < 4; ++i) (side[i] > 0 ? quad_positive : quad_negative).push_back(e[i]);
  const int down = area_of(quad_positive) >= area_of(quad_negative) ? 1 : -1;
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
