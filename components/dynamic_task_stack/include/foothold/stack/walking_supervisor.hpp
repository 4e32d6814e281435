// The walking supervisor: each foot's contact state machine (support / swing / landing, see
// walking_stack.hpp) from the pattern generator's steps and the detector's contacts, with the
// extreme selection of section IV-D. It decides which tasks act and towards what; it writes no
// rows itself: retarget() activates, deactivates and retargets the tasks of the formulation.
#pragma once

#include <array>
#include <vector>

#include <Eigen/Core>

#include "foothold/stack/stack_tasks.hpp"
#include "foothold/stack/tasks.hpp"
#include "foothold/stack/walking_types.hpp"

namespace foothold::stack {

/// The tasks the supervisor drives: the contact forces' transitions, one swing task per foot
/// and one task per sole corner of each foot.
struct WalkingTasks {
  tasks::ContactForces* contact_forces = nullptr;
  std::array<tasks::SwingFoot*, 2> swing = {nullptr, nullptr};
  std::array<std::array<tasks::FootExtreme*, 4>, 2> extremes{};
};

class WalkingSupervisor {
 public:
  /// Both feet start as supports on their four sole corners. Keeps references to both
  /// arguments (they must outlive the supervisor).
  WalkingSupervisor(const WalkingStackParameters& parameters, const std::array<SoleGeometry, 2>& soles);

  /// One tick: a step the generator starts lifts its foot (when the other one stands), the
  /// detected contacts land a foot and make it a support, points that left the terrain leave.
  /// `ankles`: each foot frame's position now (world, m), where a swing starts from.
  void update(double time, const WalkingTarget* target, const std::vector<ObservedContact>* contacts,
              const std::array<Eigen::Vector3d, 2>& ankles);
  /// Sets the tasks for the modes now: the swing task of a swinging foot, the extreme tasks
  /// of a landing foot's selected corners, the force transition of every point in the solver.
  void retarget(const WalkingTasks& tasks, double time, const WalkingTarget* target);

  const FootState& foot(int f) const { return feet_[static_cast<std::size_t>(f)]; }
  const std::array<FootState, 2>& feet() const { return feet_; }
  const WalkingCounters& counters() const { return counters_; }
  /// Sole corner i of foot f in its frame (z = sole height).
  Eigen::Vector3d sole_corner(int f, int i) const;
  /// The ankle (foot frame origin) for a sole pose on the ground.
  Eigen::Vector3d ankle_target(const Eigen::Isometry3d& sole_pose) const;

  /// Everything the supervisor carries from tick to tick (a runtime swap).
  template <class Self, class Archive>
  static void state_fields(Self& s, Archive& a) {
    for (auto& foot : s.feet_) {
      a.value(foot.mode);
      a.vector(foot.points, true);
      a.vector(foot.point_since, true);
      a.vector(foot.in_solver, true);
      a.vector(foot.seen, true);
      a.vector(foot.point_missing_since, true);
      a.value(foot.stepping);
      a.value(foot.first_case);
      a.value(foot.selection);
      a.value(foot.pivots);
      a.value(foot.target);
      a.value(foot.target_rotation);
      a.value(foot.target_level);
      a.value(foot.t_lift);
      a.value(foot.t_land);
    }
    for (auto& swing : s.swing_) SwingFootTask::state_fields(swing, a);
    a.value(s.counters_);
    a.value(s.last_swing_phase_);
    a.value(s.pending_lift_);
    a.value(s.lift_postponed_);
  }

 private:
  void update_modes(double time, const WalkingTarget* target, const std::array<Eigen::Vector3d, 2>& ankles);
  void start_swing(int f, double time, const WalkingTarget& target, const Eigen::Vector3d& ankle);
  void accept_contacts(double time, const std::vector<ObservedContact>* contacts);
  void release_points(double time, const std::array<std::vector<Eigen::Vector3d>, 2>& reported);
  void add_point(int f, const Eigen::Vector3d& local, double time);
  /// The swing target of foot f from the generator's landing sole pose.
  void set_landing_target(FootState& foot, const Eigen::Isometry3d& landing) const;
  /// FootState::in_solver from the modes and pivots; a point entering the solver restarts
  /// its force ramp.
  void select_solver_points(double time);
  void keep_widest_points(int f);
  /// Section IV-D's case for the points foot `f` has now (select_extremes).
  ExtremeSelection classify_points(int f);

  const WalkingStackParameters& p_;
  const std::array<SoleGeometry, 2>& soles_;
  std::array<FootState, 2> feet_;
  std::array<SwingFootTask, 2> swing_;   // eq. (24) trajectories
  WalkingCounters counters_;
  int last_swing_phase_ = -1;   // the generator's swing foot at the previous tick
  int pending_lift_ = -1;       // the foot whose step the generator started, not lifted yet
  bool lift_postponed_ = false;
  std::array<std::vector<Eigen::Vector3d>, 2> reported_;   // this tick's valid contacts per foot
  std::vector<Eigen::Vector2d> plane_;                      // classify_points' points in the sole plane
};

}  // namespace foothold::stack
