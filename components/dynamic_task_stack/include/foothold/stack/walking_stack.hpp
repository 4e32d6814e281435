// The walking stack of tasks of Ramos et al. 2012 (sections II and IV), without DDS: from the
// measured state, the pattern generator's reference and the detected sole contacts, the HQP
// problem  (7) dynamics  <  (3) unilateral forces, friction, torque limits  <  CoM x/y  <
// waist z/roll/pitch  <  swing foot (eq. 24, two phases)  <  foot extremes z (IV-D)  <
// posture,  on the variables x = [u; f] of the decoupled dynamics, with the output maps of
// eqs. (8) and (10).
//
// Feet: index 0 and 1 in the order of the `feet` parameter (HRP-2: right, left). Each foot is
// in one of three modes:
//   support  its contact points are in the solver (initially the four sole corners; after a
//            landing, the points the detector found, and any found later);
//   swing    lifted by the pattern generator: no contact; the ankle follows the interpolation
//            of eq. (24) through the mid point `step_height` above, then down to the landing
//            target, the sole kept level and turned to the target yaw. Contacts are only
//            accepted once the foot comes down (second phase);
//   landing  one or two points touch: they enter the solver at once, the swing task stops and
//            the extremes chosen by eqs. (25)/(26) are brought down by z tasks; each new
//            contact removes the task of the closest extreme; three points spanning an area
//            that holds the point below the ankle make it a support. Beyond the paper, for
//            rigid obstacle edges: a patch of points that misses that point tips over its edge
//            facing it, and a landing foot holds in the solver only the one or two points it
//            rotates about (select_extremes' pivots).
// The pattern generator runs open loop on its own timeline; a foot is lifted only when the
// other one is a support (a late landing postpones the next lift-off, counted).
//
// Force transitions (see README): a contact that appears has its normal force capped by a
// ramp from 0 to the robot's weight over `force_ramp_time`; the foot that the pattern
// generator will lift next has its cap lowered from the weight to 0 over the last
// `unload_time` of the double support, so that neither making nor breaking a contact steps
// the forces. Contact points are also damped: their acceleration is -contact_damping times
// their velocity instead of 0 (a foot that lands moving is stopped, not kept moving).
#pragma once

#include <algorithm>
#include <array>
#include <limits>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "foothold/hqp/problem.hpp"
#include "foothold/model/robot_model.hpp"
#include "foothold/stack/decoupled_dynamics.hpp"
#include "foothold/stack/foot_rotation.hpp"
#include "foothold/stack/tasks.hpp"

namespace foothold::stack {

struct WalkingStackParameters {
  std::array<std::string, 2> feet = {"RLEG_LINK5", "LLEG_LINK5"};
  std::string waist = "BODY";
  /// Sole corners of foot 0 (x, y in its frame, consecutive around the sole); foot 1 mirrored.
  std::array<Eigen::Vector2d, 4> sole_corners = {Eigen::Vector2d(0.11, 0.07), Eigen::Vector2d(-0.08, 0.07),
                                                 Eigen::Vector2d(-0.08, -0.045), Eigen::Vector2d(0.11, -0.045)};
  double sole_height = -0.105;      ///< z of the sole in the foot frame, m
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
  double landing_velocity = 0.05;   ///< m/s down at the landing time (touches, not hovers)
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

enum class FootMode { support, swing, landing };
const char* to_string(FootMode mode);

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
  double target_yaw = 0.0, t_lift = 0.0, t_land = 0.0;

  /// Points in the solver (in_solver).
  int solver_points() const { return static_cast<int>(std::count(in_solver.begin(), in_solver.end(), 1)); }
};

struct WalkingCounters {
  unsigned long long steps = 0, one_point_landings = 0, two_point_landings = 0, patch_landings = 0,
                     rejected_contacts = 0, postponed_lifts = 0, released_points = 0;
};

class WalkingStack {
 public:
  /// Keeps a reference to `model` (must outlive the stack). Throws std::invalid_argument
  /// naming the parameter (unknown link, wrong posture size, ...).
  WalkingStack(const model::RobotModel& model, const WalkingStackParameters& parameters);

  /// One control tick. q, v in the model's convention; `target` null when no fresh reference
  /// (the robot finishes any step, then stands with its CoM over the middle of its feet).
  /// `contacts`: the points the detector reports touching now (null: no detector, the assumed
  /// contacts stay); invalid ones (non finite, off the sole) are skipped and counted; points
  /// not reported for `release_time` leave the solver. Fills problem() and the output maps.
  void update(double time, const Eigen::VectorXd& q, const Eigen::VectorXd& v,
              const WalkingTarget* target, const std::vector<ObservedContact>* contacts);

  const hqp::HqpProblem& problem() const { return problem_; }
  /// Eq. (8): tau = tau0 + T x;  eq. (10): qdd_actuated = qdd0 + Q x.
  const Eigen::VectorXd& torque_offset() const { return tau0_; }
  const Eigen::MatrixXd& torque_matrix() const { return T_; }
  const Eigen::VectorXd& acceleration_offset() const { return qdd0_; }
  const Eigen::MatrixXd& acceleration_matrix() const { return Q_; }

  const FootState& foot(int f) const { return feet_[static_cast<std::size_t>(f)]; }
  const WalkingCounters& counters() const { return counters_; }
  const Eigen::Vector3d& com() const { return com_; }
  const Eigen::Vector3d& com_reference() const { return com_reference_; }
  const model::SE3& foot_placement(int f) const;
  const DecoupledDynamics& dynamics() const { return dynamics_; }
  const model::RobotData& data() const { return data_; }
  /// Contact points in the solver, both feet.
  int contact_points() const;
  /// Sole corner i of foot f in its frame (z = sole height).
  Eigen::Vector3d sole_corner(int f, int i) const;
  const SoleGeometry& sole(int f) const { return soles_[static_cast<std::size_t>(f)]; }

  /// Everything update() carries from one tick to the next (the feet's contact state
  /// machine, the swings, the stance, the counters), so that a stack of the same model and
  /// parameters continues exactly: a runtime swap. `Archive`: foothold::StateWriter /
  /// StateReader (saved_state_io.hpp) or anything with the same value/matrix/vector calls.
  /// Restoring may allocate (the feet's point lists take the saved sizes).
  template <class Archive>
  void save_state(Archive& archive) const { state_fields(*this, archive); }
  template <class Archive>
  void restore_state(Archive& archive) { state_fields(*this, archive); }

 private:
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
      a.value(foot.target_yaw);
      a.value(foot.t_lift);
      a.value(foot.t_land);
    }
    for (auto& swing : s.swing_) SwingFootTask::state_fields(swing, a);
    a.value(s.counters_);
    a.value(s.com_);
    a.value(s.com_reference_);
    a.value(s.stand_point_);
    a.value(s.waist_height_);
    a.value(s.initialised_);
    a.value(s.ever_walked_);
    a.value(s.last_swing_phase_);
    a.value(s.pending_lift_);
    a.value(s.lift_postponed_);
    a.matrix(s.posture_reference_, true);
    a.vector(s.force_cap_, true);
  }

  void accept_contacts(double time, const std::vector<ObservedContact>* contacts);
  void release_points(double time, const std::array<std::vector<Eigen::Vector3d>, 2>& reported);
  void add_point(int f, const Eigen::Vector3d& local, double time);
  /// FootState::in_solver from the modes and pivots; a point entering the solver restarts
  /// its force ramp.
  void select_solver_points(double time);
  void keep_widest_points(int f);
  /// Section IV-D's case for the points foot `f` has now (select_extremes).
  ExtremeSelection classify_points(int f);
  void start_swing(int f, double time, const WalkingTarget& target);
  void update_modes(double time, const WalkingTarget* target);
  Eigen::Vector3d ankle_target(const Eigen::Isometry3d& sole_pose) const;
  void build(double time, const WalkingTarget* target);
  void begin_level(const char* name);
  void finish_level();
  /// A zero row of the level being built, with its bounds, to fill in.
  Eigen::Block<Eigen::MatrixXd, 1, Eigen::Dynamic, false> new_row(double lower, double upper);
  void add_row(const Eigen::Ref<const Eigen::RowVectorXd, 0, Eigen::InnerStride<>>& row_u,
               const Eigen::Ref<const Eigen::RowVectorXd, 0, Eigen::InnerStride<>>& row_f, double lower, double upper);
  void add_task(const Eigen::Ref<const Eigen::MatrixXd>& J, const Eigen::Ref<const Eigen::VectorXd>& drift,
                const Eigen::Ref<const Eigen::VectorXd>& reference);

  const model::RobotModel& model_;
  WalkingStackParameters p_;
  model::RobotData data_;
  std::array<model::FrameIndex, 2> foot_frames_{};
  model::FrameIndex waist_frame_ = 0;
  std::array<SoleGeometry, 2> soles_;
  std::array<FootState, 2> feet_;
  std::array<SwingFootTask, 2> swing_;
  WalkingCounters counters_;
  DecoupledDynamics dynamics_;
  std::vector<ContactBody> bodies_ = std::vector<ContactBody>(2);   // one per foot, in foot order
  double weight_ = 0.0;

  Eigen::VectorXd q_, v_, posture_reference_, damping_, b_;
  Eigen::Vector3d com_ = Eigen::Vector3d::Zero(), com_reference_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d stand_point_ = Eigen::Vector3d::Zero();
  double waist_height_ = 0.0;
  bool initialised_ = false, ever_walked_ = false;
  int last_swing_phase_ = -1;   // the generator's swing foot at the previous tick
  int pending_lift_ = -1;       // the foot whose step the generator started, not lifted yet
  bool lift_postponed_ = false;

  hqp::HqpProblem problem_;
  std::vector<hqp::HqpLevel> level_pool_;   // the previous ticks' levels, reused
  Eigen::VectorXd tau0_, qdd0_, qdd_;
  Eigen::MatrixXd T_, Q_;
  Eigen::MatrixXd J_, M_u_, M_f_, M_, T_u_, T_f_, point_jacobian_;
  Eigen::VectorXd rhs_, task_rhs_ = Eigen::VectorXd(6);
  std::vector<double> force_cap_;   // per contact point, N (inf: none)
  std::array<std::vector<Eigen::Vector3d>, 2> reported_;   // this tick's valid contacts per foot
  std::vector<Eigen::Vector2d> plane_;                      // classify_points' points in the sole plane
  Eigen::MatrixXd stage_A_;         // rows of the level being built
  Eigen::VectorXd stage_lower_, stage_upper_;
  Eigen::Index staged_ = 0;
};

}  // namespace foothold::stack
