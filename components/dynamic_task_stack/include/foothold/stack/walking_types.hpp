// The data of the walking stack: its parameters, the pattern generator's reference, the
// detector's contacts, and each foot's contact state (walking_stack.hpp tells the whole story).
#pragma once

#include <algorithm>
#include <array>
#include <limits>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "foothold/foot.hpp"
#include "foothold/model/robot_description.hpp"
#include "foothold/stack/foot_rotation.hpp"

namespace foothold::stack {

struct WalkingStackParameters {
  // The robot: no defaults (take_robot() sets them from a robot description).
  std::array<std::string, 2> feet;   ///< foot links: index 0 and 1 (right, left)
  std::string waist;                 ///< waist link
  /// Sole corners of foot 0 (x, y in its frame, consecutive around the sole); foot 1 mirrored.
  std::array<Eigen::Vector2d, 4> sole_corners = {Eigen::Vector2d::Zero(), Eigen::Vector2d::Zero(),
                                                 Eigen::Vector2d::Zero(), Eigen::Vector2d::Zero()};
  double sole_height = std::numeric_limits<double>::quiet_NaN();   ///< z of the sole in the foot frame, m
  double kp_com = 10.0;             ///< 1/s^2 (paper: 10)
  double kp_waist = 1000.0;         ///< 1/s^2 (paper: 1000)
  double kp_foot_orientation = 300.0;   ///< swing sole orientation, 1/s^2
  double kp_extreme = 100.0;        ///< foot-extreme z tasks, 1/s^2
  /// Extremes are driven towards this far below the landing height (at most descent_velocity
  /// down), m: as deep as the highest obstacle, so that a corner past an obstacle's edge
  /// reaches the ground beside it.
  double extreme_depth = 0.05;
  double kv_posture = 20.0;         ///< posture damping Kv (Kp = Kv^2 / 4), 1/s
  double friction = 0.6;            ///< linearised friction pyramid (0: normal forces only)
  bool torque_limits = true;
  double step_height = 0.05;        ///< m above the higher of lift-off and landing
  double hold_below = 0.01;         ///< s: below this time left eq. (24) holds its last value
  /// m/s down when the landing time passed without contact; also the foot extremes' speed cap
  double descent_velocity = 0.1;
  double contact_damping = 20.0;    ///< 1/s
  double force_ramp_time = 0.03;    ///< s
  double unload_time = 0.08;        ///< s
  double sole_tolerance = 0.01;     ///< m: a detected point farther from the sole is rejected
  /// m^2: contact points spanning less than this (a sliver along an obstacle's edge) are a
  /// line, not a support: the foot keeps rotating down (select_extremes).
  double min_support_area = 1e-3;
  /// m: and a support must hold the point below the ankle (where the pattern generator puts
  /// the ZMP) at least this far inside its polygon; a patch that misses it (the toe on a box,
  /// the heel over a drop) is not a support: the foot keeps rotating down. -inf: area only.
  double min_center_depth = 0.0;
  /// s: a point the detector has not reported for this long leaves the solver; 0 (default):
  /// never, contacts leave only when the generator lifts the foot, as in the paper (measured
  /// on the obstacle seeds 1-30, rigid edges, before the patch selection and pruning mends:
  /// 0.02 s completes 9 of 30 walks, 0.05 s 14, never 27).
  double release_time = 0.0;
  double rank_threshold = 1e-9;
  std::vector<double> posture;      ///< actuated joints' reference, rad (empty: first measured)
  /// Viscous joint friction the actuators must overcome, N m s/rad (one value or one per
  /// joint): added to the nonlinear effects b so that eq. (8) compensates it.
  std::vector<double> joint_damping = {0.0};

  /// The feet, the waist and the sole (model::foot_sole) from a robot description; the
  /// arguments, when not empty, win over it (the plugin's feet, waist and sole_box). Throws
  /// std::invalid_argument naming the file, the link or the parameter.
  void take_robot(const model::RobotDescription& robot, const std::string& feet_links = "",
                  const std::string& waist_link = "", const std::vector<double>& sole_box = {});
  /// Throws std::invalid_argument naming the field.
  void validate() const;
};

/// The pattern generator's reference at one tick (world frame, SI). Foot poses are those of
/// the sole frame on the ground (the pattern generator's), not of the ankle.
struct WalkingTarget {
  Eigen::Vector3d com = Eigen::Vector3d::Zero(), com_velocity = Eigen::Vector3d::Zero(),
                  com_acceleration = Eigen::Vector3d::Zero();
  int swing_foot = -1;                       ///< -1: double support
  std::array<Eigen::Isometry3d, 2> foot_reference = {Eigen::Isometry3d::Identity(),
                                                     Eigen::Isometry3d::Identity()};
  /// The next landing of each foot (planned step), if the generator has one.
  std::array<bool, 2> has_landing = {false, false};
  std::array<Eigen::Isometry3d, 2> landing = {Eigen::Isometry3d::Identity(), Eigen::Isometry3d::Identity()};
  std::array<double, 2> landing_time = {0.0, 0.0};
  /// In double support: the foot the generator lifts next (-1: none) and the time left.
  int next_lift = -1;
  double time_to_lift = 0.0;
};

/// A sole point the contact detector reports touching.
struct ObservedContact {
  int foot = 0;
  Eigen::Vector3d local = Eigen::Vector3d::Zero();   ///< in the foot frame, m
};

using foothold::FootMode;   // foothold/foot.hpp: one FootMode for every component

struct FootState {
  FootMode mode = FootMode::support;
  std::vector<Eigen::Vector3d> points;           ///< contact points kept (at most 4), foot frame
  std::vector<double> point_since;               ///< time each point entered the solver, s
  /// Whether each point is in the solver: all of a support; while landing, only the one or
  /// two the foot rotates about (ExtremeSelection::pivots): more points held fixed would stop
  /// the rotation of section IV-D (three close points at a box corner lock the foot).
  std::vector<char> in_solver;
  std::vector<Eigen::Vector3d> seen;             ///< every point reported since the foot landed
  std::vector<double> point_missing_since;       ///< NaN while the detector reports the point
  bool stepping = false;                         ///< lifted by the generator, not landed yet
  ContactCase first_case = ContactCase::none;    ///< of the current/last landing
  ExtremeSelection selection;                    ///< extremes being brought down (landing)
  /// Indices into `points` of the one or two points a landing foot rotates about, from the
  /// classification of its points this tick (`selection` may still be the first case's); -1
  /// otherwise.
  std::array<int, 2> pivots = {-1, -1};
  Eigen::Vector3d target = Eigen::Vector3d::Zero();   ///< ankle landing target, world
  /// The landing sole's orientation, world: the landing yaw, tilted onto the ground under
  /// the step when the pattern generator plans it tilted (3D footsteps).
  Eigen::Matrix3d target_rotation = Eigen::Matrix3d::Identity();
  bool target_level = true;                           ///< target_rotation is a yaw only
  double t_lift = 0.0, t_land = 0.0;

  /// Points in the solver (in_solver).
  int solver_points() const { return static_cast<int>(std::count(in_solver.begin(), in_solver.end(), 1)); }
};

struct WalkingCounters {
  unsigned long long steps = 0, one_point_landings = 0, two_point_landings = 0, patch_landings = 0,
                     rejected_contacts = 0, postponed_lifts = 0, released_points = 0;
};

}  // namespace foothold::stack
