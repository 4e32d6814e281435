// Section IV-D of the paper: which foot extremes to bring down when a descending foot touches
// the terrain at only one or two points, so that the foot rotates towards the largest support
// polygon. Pure 2D geometry in the sole plane of the foot frame (x forward, y left, m).
#pragma once

#include <array>
#include <limits>
#include <vector>

#include <Eigen/Core>

namespace foothold::stack {

/// The four sole extremes (corners), in order around the sole (either direction):
/// extremes[i] and extremes[(i + 1) % 4] are consecutive.
struct SoleGeometry {
  std::array<Eigen::Vector2d, 4> extremes;
  /// The point below the ankle, where the pattern generator puts the ZMP of a single support
  /// on this foot: a support must hold it (select_extremes' min_center_depth).
  Eigen::Vector2d center = Eigen::Vector2d::Zero();

  /// HRP-2's right sole (ankle frame): x in {0.11, -0.08}, y in {-0.045, 0.07}; the left one
  /// is its mirror in y.
  static SoleGeometry hrp2_right();
  static SoleGeometry hrp2_left();
  /// A rectangle x in [back, front], y in [right, left].
  static SoleGeometry rectangle(double front, double back, double left, double right);
};

enum class ContactCase {
  none,           ///< no contact: the swing foot is not down yet
  one_point,      ///< eq. 25: the consecutive pair of the largest triangle goes down
  two_points_1_3, ///< eq. 26, Fig. 4a: the three extremes alone on one side go down
  two_points_2_2, ///< eq. 26, Fig. 4b: the pair of the larger quadrilateral goes down
  patch,          ///< three or more points around an area that misses the sole's centre: the
                  ///< extremes beyond the patch's edge facing the centre go down (not in the
                  ///< paper, which stops at three points)
  support         ///< three or more points: the foot stands, the step ends
};

const char* to_string(ContactCase contact_case);

/// Extremes whose vertical (z) task should bring them to the ground.
struct ExtremeSelection {
  ContactCase contact_case = ContactCase::none;
  std::array<bool, 4> bring_down = {false, false, false, false};
  /// The contacts the foot rotates about (indices into select_extremes' input): one for the
  /// one-point case, two for the two-point cases (the farthest two of a line) and for a patch
  /// (the ends of its tip edge); -1 when unused (none, support).
  std::array<int, 2> pivots = {-1, -1};
  int count() const;
};

/// Area of the triangle (a, b, c), eq. 25 (half the norm of the cross product).
double triangle_area(const Eigen::Vector2d& a, const Eigen::Vector2d& b, const Eigen::Vector2d& c);

/// Convex hull of `points`, counter-clockwise, without collinear points (fewer than 3 points:
/// returned as they are).
std::vector<Eigen::Vector2d> convex_hull(std::vector<Eigen::Vector2d> points);

/// Area of the convex hull of `points` (shoelace on the hull).
double convex_area(std::vector<Eigen::Vector2d> points);

/// How deep `p` lies inside the convex hull of `points`: the smallest signed distance to the
/// lines of its edges, positive inside, negative outside (-inf for fewer than 3 points or
/// collinear ones).
double depth_inside(std::vector<Eigen::Vector2d> points, const Eigen::Vector2d& p);

/// Which side of the line through `c1` and `c2` the point `p` lies on: +1 to the left of the
/// direction v = c1 - c2 (eq. 26's vector), -1 to the right, 0 on the line (within
/// `tolerance`, m). Equivalent to the sign of atan2 after the rotation of eq. 26.
int side_of_line(const Eigen::Vector2d& c1, const Eigen::Vector2d& c2, const Eigen::Vector2d& p,
                 double tolerance = 1e-9);

/// The selection for the contact points seen so far (sole-plane coordinates, foot frame).
/// 0 points: none; 1: eq. 25; 2: eq. 26 (1-3 or 2-2); 3 or more spanning at least
/// `min_support_area` (m^2) with the sole's centre at least `min_center_depth` (m) inside
/// (depth_inside): support; 3 or more spanning that area around a patch that misses the
/// centre: patch (the patch's edge facing the centre is the rotation axis); 3 or more on a
/// line or spanning less: eq. 26 with their two farthest points. Two contacts closer than
/// `merge_distance` count as one. Allocates nothing (it runs at every tick of a landing);
/// throws std::length_error beyond 64 distinct contacts.
ExtremeSelection select_extremes(const SoleGeometry& sole,
                                 const std::vector<Eigen::Vector2d>& contacts,
                                 double merge_distance = 1e-3, double min_support_area = 1e-3,
                                 double min_center_depth = -std::numeric_limits<double>::infinity());

/// When a new contact appears while extremes are being brought down, the task of the extreme
/// closest to it is removed: its index among those still selected, or -1 if none is.
int closest_selected_extreme(const SoleGeometry& sole, const ExtremeSelection& selection,
                             const Eigen::Vector2d& new_contact);

}  // namespace foothold::stack
