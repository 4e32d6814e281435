// Section IV-D of the paper: which foot extremes to bring down when a descending foot touches
// the terrain at only one or two points, so that the foot rotates towards the largest support
// polygon. Pure 2D geometry in the sole plane of the foot frame (x forward, y left, m).
#pragma once

#include <array>
#include <vector>

#include <Eigen/Core>

namespace foothold::stack {

/// The four sole extremes (corners), in order around the sole (either direction):
/// extremes[i] and extremes[(i + 1) % 4] are consecutive.
struct SoleGeometry {
  std::array<Eigen::Vector2d, 4> extremes;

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
  support         ///< three or more points: the foot stands, the step ends
};

const char* to_string(ContactCase contact_case);

/// Extremes whose vertical (z) task should bring them to the ground.
struct ExtremeSelection {
  ContactCase contact_case = ContactCase::none;
  std::array<bool, 4> bring_down = {false, false, false, false};
  int count() const;
};

/// Area of the triangle (a, b, c), eq. 25 (half the norm of the cross product).
double triangle_area(const Eigen::Vector2d& a, const Eigen::Vector2d& b, const Eigen::Vector2d& c);

/// Area of the convex hull of `points` (shoelace on the hull).
double convex_area(std::vector<Eigen::Vector2d> points);

/// Which side of the line through `c1` and `c2` the point `p` lies on: +1 to the left of the
/// direction v = c1 - c2 (eq. 26's vector), -1 to the right, 0 on the line (within
/// `tolerance`, m). Equivalent to the sign of atan2 after the rotation of eq. 26.
int side_of_line(const Eigen::Vector2d& c1, const Eigen::Vector2d& c2, const Eigen::Vector2d& p,
                 double tolerance = 1e-9);

/// The selection for the contact points seen so far (sole-plane coordinates, foot frame).
/// 0 points: none; 1: eq. 25; 2: eq. 26 (1-3 or 2-2); 3 or more spanning at least
/// `min_support_area` (m^2): support; 3 or more on a line: eq. 26 with its two farthest points.
/// Two contacts closer than `merge_distance` count as one.
ExtremeSelection select_extremes(const SoleGeometry& sole,
                                 const std::vector<Eigen::Vector2d>& contacts,
                                 double merge_distance = 1e-3, double min_support_area = 1e-3);

/// When a new contact appears while extremes are being brought down, the task of the extreme
/// closest to it is removed: its index among those still selected, or -1 if none is.
int closest_selected_extreme(const SoleGeometry& sole, const ExtremeSelection& selection,
                             const Eigen::Vector2d& new_contact);

}  // namespace foothold::stack
