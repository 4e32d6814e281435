// Velocity-reference linear MPC walking pattern generator with automatic footstep placement
// (Herdt, Diedam, Wieber, Dimitrov, Mombaur, Diehl, Advanced Robotics 2010), as used in Ramos et
// al. (Humanoids 2012) section III, eqs. 13-20.
//
// Frames and units: world frame, z up, SI units (m, s, rad). The CoM moves at the constant
// height `com_height` above the ground plane z = ground_height. A foot pose is the sole frame
// on the ground (the ankle projected on the ground): position (x, y) and yaw about z.
//
// Timeline: the MPC is solved every `sampling_period` T (a "sample"); in between, update()
// advances the state every `control_period` dt with the jerk held (exact integration of
// eq. 13), so the reference is smooth at the control rate.
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <vector>

#include "foothold/hqp/dense_qp.hpp"

namespace foothold::walking {

enum class Foot : std::uint8_t { right, left };   // the order of every component: right 0, left 1
enum class SupportPhase : std::uint8_t { double_support, right_support, left_support };

/// Most footsteps previewed by the horizon (also the bound of WalkingReference::next_steps).
constexpr int kMaxPreviewedSteps = 4;

/// Axis-aligned rectangle in a foot's frame (m): x forward, y to the robot's left.
struct Box2d {
  double x_min = 0, x_max = 0, y_min = 0, y_max = 0;
};

/// Everything configurable. validate() throws std::invalid_argument naming the parameter.
struct PatternGeneratorParameters {
  double sampling_period = 0.1;          ///< T, s, MPC sample
  int horizon = 16;                      ///< N, samples (preview N T)
  double control_period = 0.005;         ///< dt, s; T must be a whole multiple of it
  double single_support_duration = 0.7;  ///< s, a whole multiple of T
  double double_support_duration = 0.1;  ///< s, a whole multiple of T (>= T)
  double start_double_support_duration = 0.2;  ///< s, DS before the first step (>= T)
  double com_height = 0.814;             ///< m above the ground
  double gravity = 9.81;                 ///< m/s^2
  double ground_height = 0.0;            ///< m, world z of the ground plane
  double step_height = 0.05;             ///< m, apex of the swing-foot trajectory
  // Cost weights of eq. 17 (REFERENCES.md: velocity 1.0, CoP centring 1e-6, jerk 1e-5).
  double velocity_weight = 1.0;          ///< alpha
  /// Samples over which the CoM velocity is averaged before comparing it with the reference
  /// (1: Herdt 2010's instantaneous velocity; default: two steps, which cancels the sway).
  int velocity_window = 16;
  /// Weight of the instantaneous velocity error besides the windowed one: damps the
  /// alternating-step-length mode that a two-step mean cannot see.
  double instantaneous_velocity_weight = 0.05;
  double zmp_weight = 1e-6;              ///< beta
  double jerk_weight = 1e-5;             ///< gamma
  /// beta while standing and stopping: holds the CoM above the middle of the feet (the
  /// walking value lets it rest on a support edge, where round-off makes it fall).
  double standing_zmp_weight = 10.0;
  /// Sole of the RIGHT foot in its sole frame, m (the left one is mirrored in y).
  Box2d right_sole{-0.08, 0.11, -0.045, 0.07};
  /// ZMP security margins, m per side: the ZMP box is the sole shrunk by them (eq. 20's b).
  /// REFERENCES.md's 0.09 m / 0.06 m read as the total shrink (per side they would leave no
  /// box on this 0.115 m wide sole).
  double zmp_margin_x = 0.045;
  double zmp_margin_y = 0.03;
  /// Reachability of a new footstep in the frame of the previous one (m): x in [x_min, x_max],
  /// |y| in [y_min, y_max] on the new foot's side (left foot: +y of the right one).
  Box2d reachability{-0.2, 0.3, 0.16, 0.3};
  /// Adds "the capture point at the end of the horizon lies in the last support box" (two
  /// rows): a stability guarantee that Herdt 2010 does not have; it can make the QP
  /// infeasible (then the generator degrades, see MpcStatus).
  bool capture_point_constraint = false;
  /// Active-set changes per QP solve before giving up (then: fallback).
  int qp_max_iterations = 200;
  double max_step_yaw = 0.35;            ///< rad, |yaw of a step - yaw of the previous one|
  double standing_feet_distance = 0.19;  ///< m, lateral distance of the feet when standing
  /// Steps placed freely by the MPC with a zero velocity reference after a stop request,
  /// before the last step lands beside the support foot (a robot in motion needs them).
  int stopping_steps = 1;
  /// s before touch-down during which the landing target no longer moves (a whole multiple
  /// of T; 0: it may move until the landing).
  double landing_freeze_duration = 0.2;
  /// With a ground model: a next step whose sole would not rest flat (an edge under it: a
  /// stair nosing, an obstacle's side) moves to the nearest place within this radius (m, on a
  /// 1 cm grid, within the reachability) where it does and where the MPC, solved again with
  /// the step pinned there, still has a catchable plan (the capture point at the end of the
  /// horizon in the last support; up to 8 places tried). 0: steps stay where the MPC puts
  /// them. Adds the two capture-point rows to the QP (unbounded in the plain solves).
  double footstep_search_radius = 0.0;
  // Command limits (clamped beyond).
  double max_forward_velocity = 0.3;     ///< m/s, |forward|
  /// m/s, |lateral|: alternating steps gain at most (y_max - y_min) per two steps (0.0875).
  double max_lateral_velocity = 0.08;
  double max_yaw_rate = 0.4;             ///< rad/s, |yaw rate|
  /// Below these norms a command is "zero": the robot stops and stands.
  double zero_velocity_threshold = 1e-3;  ///< m/s and rad/s

  void validate() const;
};

/// Pose of a sole on the ground. The MPC plans (x, y) and yaw; the height and the tilt come
/// from the terrain under the sole (GroundModel: 3D footsteps).
struct FootPose {
  Eigen::Vector2d position = Eigen::Vector2d::Zero();  ///< m, world
  double yaw = 0.0;                                    ///< rad, about world z
  double z = 0.0;                                      ///< m, world z of the sole frame
  /// Unit normal of the ground under the sole, world: the sole frame's z axis (its x axis is
  /// the heading tilted onto the ground).
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();
};

/// The terrain as the generator sees it: where a sole placed at (x, y, yaw) rests. A
/// simulator's scene, or a height map from perception. Without one the ground is the plane
/// z = ground_height.
class GroundModel {
 public:
  virtual ~GroundModel() = default;
  /// Sets `sole.z` and `sole.normal` for the sole of `foot` at sole.position and sole.yaw;
  /// true when the sole rests flat there (on one plane, not over an edge). Called at every
  /// MPC sample for each planned step, and for the candidates of a footstep search: must not
  /// allocate.
  virtual bool place(FootPose& sole, Foot foot) const = 0;
};

/// Velocity command in the robot's heading frame.
struct VelocityCommand {
  double forward = 0.0;   ///< m/s
  double lateral = 0.0;   ///< m/s, to the left
  double yaw_rate = 0.0;  ///< rad/s, counter-clockwise
  bool walk = true;       ///< false: stop and stand whatever the velocities
};

enum class CommandResult : std::uint8_t { accepted, clamped, rejected_non_finite };

/// Outcome of the last MPC sample.
enum class MpcStatus : std::uint8_t {
  optimal,
  fallback_shifted,  ///< QP failed: the previous plan shifted by one sample is followed
  fallback_damped,   ///< QP failed longer than the horizon: the jerk damps the acceleration
};

struct PlannedStep {
  Foot foot = Foot::left;
  FootPose pose;              ///< landing pose
  double landing_time = 0.0;  ///< s
};

/// A foot's reference at one control tick.
struct FootReference {
  FootPose pose;
  double height = 0.0;       ///< m above pose.z (swing foot only)
  bool in_contact = true;
};

/// Output of the generator at one control tick (all world frame).
struct WalkingSample {
  double time = 0.0;                                          ///< s
  /// m; z = com_height above the ground level of the feet: the mean of the two soles' z,
  /// which moves to the landing foot's smoothly over each single support (slopes, stairs)
  Eigen::Vector3d com_position = Eigen::Vector3d::Zero();
  Eigen::Vector3d com_velocity = Eigen::Vector3d::Zero();     ///< m/s
  Eigen::Vector3d com_acceleration = Eigen::Vector3d::Zero(); ///< m/s^2
  Eigen::Vector2d zmp = Eigen::Vector2d::Zero();              ///< m, x - (h/g) xddot (eq. 14)
  SupportPhase phase = SupportPhase::double_support;
  double phase_time_left = 0.0;  ///< s; +infinity while standing
  bool walking = false;          ///< false: standing still in double support
  FootReference left_foot, right_foot;
  bool has_swing_target = false;
  PlannedStep swing_target;      ///< where and when the swinging (or next) foot lands
  int num_planned_steps = 0;     ///< previewed steps with at least one sample in the horizon
  std::array<PlannedStep, kMaxPreviewedSteps> planned_steps{};
  MpcStatus mpc_status = MpcStatus::optimal;
  bool sample_boundary = false;  ///< true when an MPC sample was solved at this tick
};

/// The generator. Construction validates and preallocates; update() does not allocate.
class HerdtPatternGenerator {
 public:
  explicit HerdtPatternGenerator(const PatternGeneratorParameters& parameters);

  /// Standing in double support at `time` (s), feet side by side: the right foot at
  /// `right_foot`, the left one `standing_feet_distance` to its left with the same yaw; the
  /// CoM at rest above the middle of the two ZMP boxes.
  void reset(const FootPose& right_foot, double time = 0.0);
  /// Standing in double support at `time` (s) on feet where they are (e.g. measured after a
  /// controller restart): heading the mean of their yaws, the CoM at rest above the middle
  /// of the two ZMP boxes (set_com_state() moves it where it is measured).
  void reset(const FootPose& left_foot, const FootPose& right_foot, double time);

  /// The command used from the next MPC sample on. Clamped to the limits; a non-finite
  /// command is ignored (the last valid one holds) and counted.
  CommandResult set_command(const VelocityCommand& command);
  /// True when the last set_command() was clamped and the one before was not: report a
  /// clamped command once per episode, not at every tick.
  bool clamp_episode_started() const { return clamp_episode_started_; }

  /// The terrain under the footsteps (not owned; must outlive the generator; null: the plane
  /// z = ground_height). The feet on the ground are placed on it at once.
  void set_ground_model(const GroundModel* ground);

  /// Overwrites the CoM state (x, y: position m, velocity m/s, acceleration m/s^2), e.g. from
  /// feedback; the next update() re-solves the MPC from it.
  void set_com_state(const Eigen::Vector3d& x_state, const Eigen::Vector3d& y_state);

  /// One control period: the reference at the current time, then the state advanced by dt.
  const WalkingSample& update();

  const PatternGeneratorParameters& parameters() const { return parameters_; }
  const WalkingSample& last_sample() const { return sample_; }
  const VelocityCommand& command() const { return command_; }
  std::uint64_t non_finite_commands() const { return non_finite_commands_; }
  std::uint64_t failed_solves() const { return failed_solves_; }
  int previewed_steps() const { return num_steps_; }
  int num_variables() const { return num_variables_; }
  int num_inequalities() const { return num_inequalities_; }
  /// ZMP box of a foot in its own frame (sole shrunk by the margins), m.
  Box2d zmp_box(Foot foot) const;
  /// Next steps moved off an edge by the footstep search, and searches that found no place.
  std::uint64_t moved_steps() const { return moved_steps_; }
  std::uint64_t unplaceable_steps() const { return unplaceable_steps_; }
  /// Jerks (x then y, 2N) and footsteps (x then y, 2M) of the last optimal QP.
  const Eigen::VectorXd& last_solution() const { return solution_; }
  /// Solve statistics of the last QP.
  int last_qp_iterations() const { return solver_.iterations(); }
  /// For benchmarks: re-solves the current sample's QP (cold or warm-started).
  hqp::QpStatus solve_current_sample(bool warm_start);
  /// The solver's last iterate (2N + 2M), e.g. after solve_current_sample().
  Eigen::Ref<const Eigen::VectorXd> qp_solution() const { return solver_.x(); }

  /// Everything update() carries from one tick to the next (the gait, the CoM state, the
  /// warm start, the counters, the last sample), so that a generator of the same parameters
  /// continues exactly: a runtime swap. `Archive`: foothold::StateWriter / StateReader
  /// (saved_state_io.hpp) or anything with the same value/matrix/vector calls.
  template <class Archive>
  void save_state(Archive& archive) const { state_fields(*this, archive); }
  template <class Archive>
  void restore_state(Archive& archive) { state_fields(*this, archive); }

 private:
  template <class Self, class Archive>
  static void state_fields(Self& g, Archive& a) {
    a.value(g.mode_);
    a.value(g.support_foot_);
    a.value(g.left_);
    a.value(g.right_);
    a.value(g.interval_elapsed_);
    a.value(g.interval_length_);
    a.value(g.interval_ds_samples_);
    a.value(g.planned_);
    a.vector(g.instants_);
    a.value(g.heading_);
    a.value(g.state_x_);
    a.value(g.state_y_);
    a.value(g.jerk_x_);
    a.value(g.jerk_y_);
    a.value(g.time_);
    a.value(g.start_time_);
    a.value(g.ticks_);
    a.value(g.tick_in_sample_);
    a.matrix(g.solution_);
    a.matrix(g.previous_solution_);
    a.vector(g.last_rows_);
    a.value(g.have_last_rows_);
    a.value(g.command_);
    a.value(g.non_finite_commands_);
    a.value(g.failed_solves_);
    a.value(g.clamped_);
    a.value(g.clamp_episode_started_);
    a.value(g.samples_since_success_);
    a.value(g.moved_steps_);
    a.value(g.unplaceable_steps_);
    a.value(g.interval_changed_);
    a.value(g.first_interval_);
    a.value(g.landing_frozen_);
    a.value(g.stop_steps_left_);
    a.value(g.sample_);
  }

  // Support of the ZMP at one horizon instant: one foot (fixed: index 0; or previewed step
  // j >= 1), or the rectangle spanned by two fixed parallel feet (standing / stopping).
  struct InstantSupport {
    int step = 0;                // 0: current support foot, j >= 1: previewed step j
    bool double_fixed = false;   // the fixed two-feet rectangle
  };
  enum class Mode : std::uint8_t { standing, walking, stopping };

  void start_sample();              // gait bookkeeping at a sample boundary
  void plan_orientations();         // footstep yaws, before the position QP
  void build_horizon();             // instant supports, velocity references
  void build_qp();                  // H, g, C_in, bounds of the current sample
  hqp::QpStatus solve_qp(bool warm_start);
  void apply_fallback();
  void fill_sample();               // output at the current time
  void integrate(double dt);        // exact jerk integration of eq. 13
  FootPose step_pose(int step) const;  // 0: support foot, j: planned step j
  Foot step_foot(int step) const;
  FootPose parking_pose() const;       // the stopping step, beside the support foot
  /// z and normal of `pose` from the ground model (or the plane ground_height); true when
  /// the sole rests flat there.
  bool place(FootPose& pose, Foot foot) const;
  /// The planned steps from the last solution, placed on the ground; true when step 1 rests
  /// flat.
  bool take_planned_steps();
  /// The footstep search: the nearest place of step 1 where its sole rests flat, from the
  /// candidate `from` on (advanced past it); false when there is none within the radius and
  /// the reachability.
  bool search_flat_step(FootPose& step, std::size_t& from) const;
  /// Re-solves the sample's QP with step 1 pinned at `position` and its plan catchable (the
  /// capture point at the end of the horizon in the last support); true when optimal.
  bool solve_with_step(const Eigen::Vector2d& position);
  /// The next step, which does not rest flat, moved off its edge (search_flat_step,
  /// solve_with_step); true if moved.
  bool move_step_off_edge();
  /// Ground level of the CoM (m) and its rate and acceleration at the current time, the
  /// swinging foot landing at height `landing_z`.
  Eigen::Vector3d ground_level(double in_interval, double ds_time, double length, double landing_z) const;
  double standing_heading() const;     // the mean yaw of the feet on the ground
  /// Rectangle spanned by two parallel feet, in the right foot's frame (inside their hull).
  Box2d double_support_box(const FootPose& left, const FootPose& right) const;
  void fixed_pair(FootPose& left, FootPose& right) const;  // feet of a double_fixed instant
  Eigen::Vector2d box_center_world(Foot foot, const FootPose& pose) const;
  double interval_time_left() const;   // s, until the current interval's landing

  PatternGeneratorParameters parameters_;
  int ticks_per_sample_ = 0, ss_samples_ = 0, ds_samples_ = 0, start_ds_samples_ = 0;
  int interval_samples_ = 0;  // regular step interval, DS + SS
  int freeze_samples_ = 0;    // landing_freeze_duration in samples
  int num_steps_ = 0, num_variables_ = 0, num_inequalities_ = 0;

  // Horizon matrices of eqs. 15-16 (N x 3, N x N) and the cost blocks they give.
  Eigen::MatrixXd Pvs_, Pvu_, Pzs_, Pzu_;
  Eigen::MatrixXd Avs_, Avu_;  // windowed means of the velocity rows
  Eigen::MatrixXd jerk_hessian_walk_, jerk_hessian_stand_;  // N x N jerk blocks of H
  Eigen::Vector3d capture_s_ = Eigen::Vector3d::Zero();     // capture point at N: state part
  Eigen::RowVectorXd capture_u_;                            // ... and jerk part (N)

  // QP data, preallocated.
  Eigen::MatrixXd H_, C_eq_, C_in_;
  Eigen::VectorXd g_, d_eq_, lower_, upper_, solution_, previous_solution_;
  Eigen::VectorXd vref_x_, vref_y_, zref_const_x_, zref_const_y_;
  Eigen::MatrixXd U_;  // N x M selection of eqs. 18-19
  hqp::DenseQpSolver solver_;
  std::vector<hqp::RowStatus> warm_rows_;
  const GroundModel* ground_ = nullptr;
  std::vector<Eigen::Vector2d> search_offsets_;   // footstep search, nearest first (heading frame)
  static constexpr int kMaxStepMoves = 8;         // flat places tried in the MPC per sample
  bool capture_rows_ = false;                     // the QP has the capture-point rows
  std::array<std::array<double, 2>, 2> capture_bounds_{};   // their bounds this sample
  std::uint64_t moved_steps_ = 0, unplaceable_steps_ = 0;

  // Gait state.
  Mode mode_ = Mode::standing;
  Foot support_foot_ = Foot::right;
  FootPose left_, right_;          // feet on the ground (the swing foot: its lift-off pose)
  int interval_elapsed_ = 0;       // samples elapsed in the current interval
  int interval_length_ = 0;        // samples of the current interval
  int interval_ds_samples_ = 0;    // its leading double support
  std::array<FootPose, kMaxPreviewedSteps + 1> planned_{};  // [1..M] this sample's steps
  std::vector<InstantSupport> instants_;  // N
  double heading_ = 0.0;           // rad, reference heading integrated from the yaw rate

  // Continuous state: (position, velocity, acceleration) in x and y; jerk held.
  Eigen::Vector3d state_x_ = Eigen::Vector3d::Zero(), state_y_ = Eigen::Vector3d::Zero();
  double jerk_x_ = 0.0, jerk_y_ = 0.0;
  double time_ = 0.0, start_time_ = 0.0;
  std::uint64_t ticks_ = 0;
  int tick_in_sample_ = 0;
  Eigen::VectorXd work_n_, work_m_;  // scratch, N and M
  std::vector<hqp::RowStatus> last_rows_;  // row statuses of the last optimal solve
  bool have_last_rows_ = false;

  VelocityCommand command_{0.0, 0.0, 0.0, false};
  std::uint64_t non_finite_commands_ = 0, failed_solves_ = 0;
  bool clamped_ = false, clamp_episode_started_ = false;
  int samples_since_success_ = 0;
  bool interval_changed_ = false;
  bool first_interval_ = false;
  bool landing_frozen_ = false;    // this sample: step 1 pinned (an equality)
  bool landing_frozen() const;
  int stop_steps_left_ = 0;        // stopping: free steps before the parking one
  bool parking() const { return mode_ == Mode::stopping && stop_steps_left_ <= 0; }    // the interval that starts from standing
  WalkingSample sample_;
};

}  // namespace foothold::walking
