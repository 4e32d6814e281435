// Herdt et al. 2010 velocity-reference MPC; see pattern_generator.hpp for the conventions.
//
// Gait timeline, in samples. A "step interval" j begins when foot f_j lands: its leading
// double support (both feet down) then the single support on f_j, and it ends when the next
// foot lands. Every ZMP instant t_k + iT of interval j is constrained to f_j's box (eq. 20):
// the end of a double support (the instant the old foot lifts) and the landing instant (the
// end of the single support) are both instants where f_j alone is sure to carry the robot,
// and during the double support the ZMP crosses from the old foot to f_j between two
// instants, inside the convex hull of both feet. This is Herdt's choice of constraining the
// ZMP to one foot per instant, which keeps the QP linear in the footstep positions.
// Standing (and the samples of the first double support, and after the stopping step has
// landed) constrains the ZMP to the rectangle spanned by the two fixed parallel feet.
#include "foothold/walking/pattern_generator.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace foothold::walking {
namespace {

using hqp::QpStatus;
using hqp::RowStatus;

void require(bool condition, const char* parameter, const std::string& expectation) {
  if (!condition)
    throw std::invalid_argument(std::string("pattern generator parameter '") + parameter +
                                "': " + expectation);
}

void require_positive(double value, const char* parameter) {
  require(std::isfinite(value) && value > 0.0, parameter,
          "must be finite and > 0 (is " + std::to_string(value) + ")");
}

// value / unit as a whole number, or -1.
int whole_multiple(double value, double unit) {
  const double ratio = value / unit;
  const double rounded = std::round(ratio);
  return std::abs(ratio - rounded) < 1e-9 * std::max(1.0, ratio) ? static_cast<int>(rounded)
                                                                   : -1;
}

Eigen::Vector2d rotate(double yaw, const Eigen::Vector2d& v) {
  const double c = std::cos(yaw), s = std::sin(yaw);
  return {c * v.x() - s * v.y(), s * v.x() + c * v.y()};
}

double wrap_angle(double angle) { return std::remainder(angle, 2.0 * M_PI); }

// C2 smooth step 0 -> 1 (zero velocity and acceleration at both ends).
double smooth_step(double s) { return s * s * s * (10.0 + s * (-15.0 + 6.0 * s)); }

Foot other(Foot foot) { return foot == Foot::left ? Foot::right : Foot::left; }

}  // namespace

void PatternGeneratorParameters::validate() const {
  require_positive(sampling_period, "sampling_period");
  require(horizon >= 2 && horizon <= 200, "horizon", "must be in [2, 200] samples");
  require_positive(control_period, "control_period");
  require(whole_multiple(sampling_period, control_period) >= 1, "control_period",
          "sampling_period must be a whole multiple of it");
  require(whole_multiple(single_support_duration, sampling_period) >= 1,
          "single_support_duration", "must be a whole multiple (>= 1) of sampling_period");
  require(whole_multiple(double_support_duration, sampling_period) >= 1,
          "double_support_duration", "must be a whole multiple (>= 1) of sampling_period");
  require(whole_multiple(start_double_support_duration, sampling_period) >= 1,
          "start_double_support_duration",
          "must be a whole multiple (>= 1) of sampling_period");
  require_positive(com_height, "com_height");
  require_positive(gravity, "gravity");
  require(std::isfinite(ground_height), "ground_height", "must be finite");
  require(std::isfinite(footstep_search_radius) && footstep_search_radius >= 0.0 &&
              footstep_search_radius <= 0.5,
          "footstep_search_radius", "must be within [0, 0.5] m");
  require(std::isfinite(step_height) && step_height >= 0.0, "step_height",
          "must be finite and >= 0");
  require_positive(velocity_weight, "velocity_weight");
  require(std::isfinite(instantaneous_velocity_weight) && instantaneous_velocity_weight >= 0.0,
          "instantaneous_velocity_weight", "must be finite and >= 0");
  require(velocity_window >= 1 && velocity_window <= 100, "velocity_window",
          "must be in [1, 100] samples");
  require_positive(zmp_weight, "zmp_weight");
  require_positive(jerk_weight, "jerk_weight");
  require_positive(standing_zmp_weight, "standing_zmp_weight");
  require(right_sole.x_min < right_sole.x_max && right_sole.y_min < right_sole.y_max,
          "right_sole", "needs x_min < x_max and y_min < y_max");
  require(std::isfinite(zmp_margin_x) && zmp_margin_x >= 0.0 &&
              right_sole.x_max - right_sole.x_min > 2.0 * zmp_margin_x,
          "zmp_margin_x", "must be >= 0 and leave a non-empty ZMP box (sole length > 2 margin)");
  require(std::isfinite(zmp_margin_y) && zmp_margin_y >= 0.0 &&
              right_sole.y_max - right_sole.y_min > 2.0 * zmp_margin_y,
          "zmp_margin_y", "must be >= 0 and leave a non-empty ZMP box (sole width > 2 margin)");
  require(reachability.x_min <= 0.0 && reachability.x_max >= 0.0 &&
              reachability.x_min < reachability.x_max,
          "reachability", "x range must contain 0 (stepping beside the support foot)");
  require(reachability.y_min > 0.0 && reachability.y_min < reachability.y_max, "reachability",
          "needs 0 < y_min < y_max (the new foot on its own side)");
  require(std::isfinite(max_step_yaw) && max_step_yaw >= 0.0 && max_step_yaw < 1.5,
          "max_step_yaw", "must be in [0, 1.5) rad");
  require(standing_feet_distance >= reachability.y_min &&
              standing_feet_distance <= reachability.y_max,
          "standing_feet_distance", "must lie in [reachability y_min, y_max]");
  require(qp_max_iterations >= 1 && qp_max_iterations <= 100000, "qp_max_iterations",
          "must be in [1, 100000]");
  require(whole_multiple(landing_freeze_duration, sampling_period) >= 0 &&
              landing_freeze_duration < single_support_duration,
          "landing_freeze_duration",
          "must be a whole multiple (>= 0) of sampling_period, below single_support_duration");
  require(stopping_steps >= 0 && stopping_steps <= 10, "stopping_steps", "must be in [0, 10]");
  require(std::isfinite(max_forward_velocity) && max_forward_velocity >= 0.0,
          "max_forward_velocity", "must be finite and >= 0");
  require(std::isfinite(max_lateral_velocity) && max_lateral_velocity >= 0.0,
          "max_lateral_velocity", "must be finite and >= 0");
  require(std::isfinite(max_yaw_rate) && max_yaw_rate >= 0.0, "max_yaw_rate",
          "must be finite and >= 0");
  require_positive(zero_velocity_threshold, "zero_velocity_threshold");
  const int interval = whole_multiple(single_support_duration, sampling_period) +
                       whole_multiple(double_support_duration, sampling_period);
  const int steps = (horizon - 1 + interval - 1) / interval;
  require(steps <= kMaxPreviewedSteps, "horizon",
          "previews " + std::to_string(steps) + " steps; at most " +
              std::to_string(kMaxPreviewedSteps) + " supported");
}

HerdtPatternGenerator::HerdtPatternGenerator(const PatternGeneratorParameters& parameters)
    : parameters_(parameters) {
  parameters_.validate();
  const PatternGeneratorParameters& p = parameters_;
  const int N = p.horizon;
  const double T = p.sampling_period, h_g = p.com_height / p.gravity;
  ticks_per_sample_ = whole_multiple(T, p.control_period);
  ss_samples_ = whole_multiple(p.single_support_duration, T);
  ds_samples_ = whole_multiple(p.double_support_duration, T);
  start_ds_samples_ = whole_multiple(p.start_double_support_duration, T);
  freeze_samples_ = whole_multiple(p.landing_freeze_duration, T);
  interval_samples_ = ss_samples_ + ds_samples_;
  // The current interval has r >= 1 instants left; step j has instants iff N > r + (j-1) L.
  num_steps_ = std::max(1, (N - 1 + interval_samples_ - 1) / interval_samples_);
  num_variables_ = 2 * N + 2 * num_steps_;
  // The capture-point rows: always with capture_point_constraint; with the footstep search,
  // bounded only when a moved step's plan is checked (unbounded rows never become active).
  capture_rows_ = p.capture_point_constraint || p.footstep_search_radius > 0.0;
  num_inequalities_ = 2 * N + 2 * num_steps_ + (capture_rows_ ? 2 : 0);

  // Eqs. 15-16: instant i = 1..N (row i-1), jerk j = 0..N-1.
  Pvs_.setZero(N, 3);
  Pvu_.setZero(N, N);
  Pzs_.setZero(N, 3);
  Pzu_.setZero(N, N);
  for (int i = 1; i <= N; ++i) {
    Pvs_.row(i - 1) << 0.0, 1.0, i * T;
    Pzs_.row(i - 1) << 1.0, i * T, i * i * T * T / 2.0 - h_g;
    for (int j = 0; j < i; ++j) {
      const int m = i - 1 - j;
      Pvu_(i - 1, j) = (1 + 2 * m) * T * T / 2.0;
      Pzu_(i - 1, j) = (1 + 3 * m + 3 * m * m) * T * T * T / 6.0 - T * h_g;
    }
  }
  // Walking velocity cost on the mean over the last `velocity_window` predicted instants
  // (eq. 17's "desired mean value for the speed"): averaging over two steps leaves the
  // lateral sway free, which instantaneous tracking fights (it then hardly side-steps). Only
  // predicted instants are averaged: past ones would make the MPC compensate old errors.
  const int W = p.velocity_window;
  Eigen::MatrixXd average = Eigen::MatrixXd::Zero(N, N);
  for (int i = 1; i <= N; ++i) {
    const int first = std::max(1, i - W + 1);
    for (int m = first; m <= i; ++m) average(i - 1, m - 1) = 1.0 / (i - first + 1);
  }
  Avs_ = average * Pvs_;
  Avu_ = average * Pvu_;
  const Eigen::MatrixXd jerk_term = p.jerk_weight * Eigen::MatrixXd::Identity(N, N);
  jerk_hessian_walk_ = p.velocity_weight * Avu_.transpose() * Avu_ +
                       p.instantaneous_velocity_weight * Pvu_.transpose() * Pvu_ +
                       p.zmp_weight * Pzu_.transpose() * Pzu_ + jerk_term;
  jerk_hessian_stand_ = p.velocity_weight * Pvu_.transpose() * Pvu_ +
                        p.standing_zmp_weight * Pzu_.transpose() * Pzu_ + jerk_term;
  // Capture point at the end of the horizon: x_N + xdot_N / omega, omega = sqrt(g / h).
  const double omega = std::sqrt(p.gravity / p.com_height);
  capture_s_ << 1.0, N * T + 1.0 / omega, N * N * T * T / 2.0 + N * T / omega;
  capture_u_.setZero(N);
  for (int j = 0; j < N; ++j) {
    const int m = N - 1 - j;
    capture_u_(j) = (1 + 3 * m + 3 * m * m) * T * T * T / 6.0 + Pvu_(N - 1, j) / omega;
  }

  const int n = num_variables_, m = num_inequalities_, M = num_steps_;
  H_.setZero(n, n);
  g_.setZero(n);
  C_eq_.setZero(2, n);  // the frozen landing position, when frozen
  d_eq_.setZero(2);
  C_in_.setZero(m, n);
  lower_.setZero(m);
  upper_.setZero(m);
  solution_.setZero(n);
  previous_solution_.setZero(n);
  vref_x_.setZero(N);
  vref_y_.setZero(N);
  zref_const_x_.setZero(N);
  zref_const_y_.setZero(N);
  U_.setZero(N, M);
  work_n_.setZero(N);
  work_m_.setZero(M);
  instants_.assign(static_cast<std::size_t>(N), InstantSupport{});
  warm_rows_.assign(static_cast<std::size_t>(m), RowStatus::inactive);
  last_rows_.assign(static_cast<std::size_t>(m), RowStatus::inactive);

  solver_.resize(n, 2, m);
  solver_.settings().max_iterations = p.qp_max_iterations;
  // Footstep search candidates on a 1 cm grid within the radius, nearest first.
  constexpr double kGrid = 0.01;
  const int reach = static_cast<int>(std::floor(p.footstep_search_radius / kGrid + 1e-9));
  for (int i = -reach; i <= reach; ++i)
    for (int j = -reach; j <= reach; ++j)
      if ((i != 0 || j != 0) && std::hypot(i, j) <= reach + 1e-9) search_offsets_.emplace_back(kGrid * i, kGrid * j);
  std::stable_sort(search_offsets_.begin(), search_offsets_.end(),
                   [](const Eigen::Vector2d& a, const Eigen::Vector2d& b) { return a.squaredNorm() < b.squaredNorm(); });
  reset(FootPose{Eigen::Vector2d(0.0, -p.standing_feet_distance / 2.0), 0.0});
}

Box2d HerdtPatternGenerator::zmp_box(Foot foot) const {
  const Box2d& s = parameters_.right_sole;
  const double mx = parameters_.zmp_margin_x, my = parameters_.zmp_margin_y;
  Box2d right{s.x_min + mx, s.x_max - mx, s.y_min + my, s.y_max - my};
  if (foot == Foot::right) return right;
  return Box2d{right.x_min, right.x_max, -right.y_max, -right.y_min};
}

Eigen::Vector2d HerdtPatternGenerator::box_center_world(Foot foot, const FootPose& pose) const {
  const Box2d b = zmp_box(foot);
  return pose.position +
         rotate(pose.yaw, Eigen::Vector2d((b.x_min + b.x_max) / 2, (b.y_min + b.y_max) / 2));
}

Box2d HerdtPatternGenerator::double_support_box(const FootPose& left,
                                                const FootPose& right) const {
  // The feet are parallel (standing, or the stopping step); with overlapping x ranges the
  // rectangle [common x] x [right y_min, left y_max] lies inside their convex hull.
  const Eigen::Vector2d d = rotate(-right.yaw, left.position - right.position);
  const Box2d r = zmp_box(Foot::right), l = zmp_box(Foot::left);
  Box2d box{std::max(r.x_min, d.x() + l.x_min), std::min(r.x_max, d.x() + l.x_max), r.y_min,
            d.y() + l.y_max};
  if (box.x_min > box.x_max) box.x_min = box.x_max = (box.x_min + box.x_max) / 2;
  return box;
}

void HerdtPatternGenerator::reset(const FootPose& right_foot, double time) {
  FootPose left;
  left.yaw = right_foot.yaw;
  left.position = right_foot.position +
                  rotate(right_foot.yaw, Eigen::Vector2d(0.0, parameters_.standing_feet_distance));
  reset(left, right_foot, time);
}

bool HerdtPatternGenerator::place(FootPose& pose, Foot foot) const {
  if (ground_) return ground_->place(pose, foot);
  pose.z = parameters_.ground_height;
  pose.normal = Eigen::Vector3d::UnitZ();
  return true;
}

bool HerdtPatternGenerator::take_planned_steps() {
  const int N = parameters_.horizon, M = num_steps_;
  bool first_flat = true;
  for (int j = 1; j <= M; ++j) {
    if (parking() && j == 1) continue;  // the parking step is fixed
    FootPose& step = planned_[static_cast<std::size_t>(j)];
    step.position = Eigen::Vector2d(solution_(2 * N + j - 1), solution_(2 * N + M + j - 1));
    const bool flat = place(step, step_foot(j));
    if (j == 1) first_flat = flat;
  }
  return first_flat;
}

void HerdtPatternGenerator::set_ground_model(const GroundModel* ground) {
  ground_ = ground;
  place(left_, Foot::left);
  place(right_, Foot::right);
  for (int j = 1; j <= num_steps_; ++j) place(planned_[static_cast<std::size_t>(j)], step_foot(j));
  fill_sample();
}

void HerdtPatternGenerator::reset(const FootPose& left_foot, const FootPose& right_foot,
                                  double time) {
  left_ = left_foot;
  right_ = right_foot;
  place(left_, Foot::left);
  place(right_, Foot::right);
  const Eigen::Vector2d com =
      (box_center_world(Foot::left, left_) + box_center_world(Foot::right, right_)) / 2.0;
  state_x_ << com.x(), 0.0, 0.0;
  state_y_ << com.y(), 0.0, 0.0;
  jerk_x_ = jerk_y_ = 0.0;
  mode_ = Mode::standing;
  support_foot_ = Foot::right;
  interval_elapsed_ = interval_length_ = interval_ds_samples_ = 0;
  heading_ = standing_heading();
  for (auto& step : planned_) step = right_;
  start_time_ = time_ = time;
  ticks_ = 0;
  tick_in_sample_ = 0;
  command_ = VelocityCommand{0.0, 0.0, 0.0, false};
  samples_since_success_ = 0;
  have_last_rows_ = false;
  interval_changed_ = false;
  first_interval_ = false;
  solution_.setZero();
  previous_solution_.setZero();
  sample_ = WalkingSample{};
  fill_sample();
}

double HerdtPatternGenerator::standing_heading() const {
  // Parallel feet (every stop ends so): exactly their yaw, so that nothing moves by round-off.
  if (left_.yaw == right_.yaw) return right_.yaw;
  return std::atan2(std::sin(left_.yaw) + std::sin(right_.yaw),
                    std::cos(left_.yaw) + std::cos(right_.yaw));
}

CommandResult HerdtPatternGenerator::set_command(const VelocityCommand& command) {
  if (!std::isfinite(command.forward) || !std::isfinite(command.lateral) ||
      !std::isfinite(command.yaw_rate)) {
    ++non_finite_commands_;
    clamp_episode_started_ = false;
    return CommandResult::rejected_non_finite;
  }
  const PatternGeneratorParameters& p = parameters_;
  VelocityCommand c = command;
  c.forward = std::clamp(c.forward, -p.max_forward_velocity, p.max_forward_velocity);
  c.lateral = std::clamp(c.lateral, -p.max_lateral_velocity, p.max_lateral_velocity);
  c.yaw_rate = std::clamp(c.yaw_rate, -p.max_yaw_rate, p.max_yaw_rate);
  const bool clamped =
      c.forward != command.forward || c.lateral != command.lateral || c.yaw_rate != command.yaw_rate;
  command_ = c;
  clamp_episode_started_ = clamped && !clamped_;
  clamped_ = clamped;
  return clamped ? CommandResult::clamped : CommandResult::accepted;
}

void HerdtPatternGenerator::set_com_state(const Eigen::Vector3d& x_state,
                                          const Eigen::Vector3d& y_state) {
  state_x_ = x_state;
  state_y_ = y_state;
}

Foot HerdtPatternGenerator::step_foot(int step) const {
  return step % 2 == 0 ? support_foot_ : other(support_foot_);
}

FootPose HerdtPatternGenerator::step_pose(int step) const {
  if (step == 0) return support_foot_ == Foot::left ? left_ : right_;
  return planned_[static_cast<std::size_t>(step)];
}

FootPose HerdtPatternGenerator::parking_pose() const {
  const FootPose support = step_pose(0);
  const double side = support_foot_ == Foot::right ? 1.0 : -1.0;  // the other foot's side
  FootPose park;
  park.position = support.position + rotate(support.yaw, Eigen::Vector2d(0.0, side * parameters_.standing_feet_distance));
  park.yaw = support.yaw;
  place(park, other(support_foot_));
  return park;
}

void HerdtPatternGenerator::fixed_pair(FootPose& left, FootPose& right) const {
  if (parking()) {
    const FootPose park = parking_pose();
    left = support_foot_ == Foot::left ? left_ : park;
    right = support_foot_ == Foot::right ? right_ : park;
  } else {
    left = left_;
    right = right_;
  }
}

double HerdtPatternGenerator::interval_time_left() const {
  return (interval_length_ - interval_elapsed_) * parameters_.sampling_period -
         tick_in_sample_ * parameters_.control_period;
}

void HerdtPatternGenerator::start_sample() {
  interval_changed_ = false;
  if (mode_ != Mode::standing) {
    ++interval_elapsed_;
    if (interval_elapsed_ >= interval_length_) {  // the swing foot lands
      const Foot landing = other(support_foot_);
      const bool parked = parking();
      (landing == Foot::left ? left_ : right_) = parked ? parking_pose() : planned_[1];
      if (parked) {
        mode_ = Mode::standing;
      } else {
        if (mode_ == Mode::stopping) --stop_steps_left_;
        support_foot_ = landing;
        interval_elapsed_ = 0;
        interval_length_ = interval_samples_;
        interval_ds_samples_ = ds_samples_;
        interval_changed_ = true;
        first_interval_ = false;
        for (int j = 1; j < num_steps_; ++j)
          planned_[static_cast<std::size_t>(j)] = planned_[static_cast<std::size_t>(j + 1)];
      }
    }
  }
  const double speed = std::hypot(command_.forward, command_.lateral);
  const bool walk_requested = command_.walk && (speed > parameters_.zero_velocity_threshold ||
                                                std::abs(command_.yaw_rate) >
                                                    parameters_.zero_velocity_threshold);
  switch (mode_) {
    case Mode::standing:
      if (walk_requested) {
        // Step first with the foot on the side we go to.
        const double side = command_.lateral != 0.0 ? command_.lateral : command_.yaw_rate;
        support_foot_ = side < 0.0 ? Foot::left : Foot::right;
        mode_ = Mode::walking;
        interval_elapsed_ = 0;
        interval_ds_samples_ = start_ds_samples_;
        interval_length_ = start_ds_samples_ + ss_samples_;
        first_interval_ = true;
        heading_ = standing_heading();
        have_last_rows_ = false;
      }
      break;
    case Mode::walking:
      if (!walk_requested) {
        // Nothing lifted yet in the first double support: just stand again.
        const bool lifted = !(first_interval_ && interval_elapsed_ < interval_ds_samples_);
        mode_ = lifted ? Mode::stopping : Mode::standing;
        // A frozen landing is kept: the parking step can only be the next one.
        stop_steps_left_ = std::max(parameters_.stopping_steps, landing_frozen() ? 1 : 0);
      }
      break;
    case Mode::stopping:
      if (walk_requested) mode_ = Mode::walking;
      break;
  }
}

bool HerdtPatternGenerator::landing_frozen() const {
  // Only a target the MPC placed in an earlier sample of this single support.
  const int left = interval_length_ - interval_elapsed_;
  return mode_ != Mode::standing && !parking() && left <= freeze_samples_ &&
         interval_elapsed_ > interval_ds_samples_;
}

void HerdtPatternGenerator::plan_orientations() {
  const PatternGeneratorParameters& p = parameters_;
  const double T = p.sampling_period;
  const int r = interval_length_ - interval_elapsed_;
  FootPose previous = step_pose(0);
  for (int j = 1; j <= num_steps_; ++j) {
    FootPose& step = planned_[static_cast<std::size_t>(j)];
    const double side = step_foot(j) == Foot::left ? 1.0 : -1.0;
    double stride_x = 0.0, stride_y = 0.0;
    if (mode_ == Mode::standing || (j == 1 && landing_frozen_)) {
      if (mode_ == Mode::standing) step = step_foot(j) == Foot::left ? left_ : right_;
      previous = step;
      continue;
    }
    if (mode_ == Mode::walking) {
      // Yaw: the reference heading in the middle of the step's support interval, limited
      // relative to the previous foot (the 1D QP of Herdt et al. with a box: a clamp).
      const double t_mid = (r + (j - 1) * interval_samples_ + interval_samples_ / 2.0) * T;
      const double wanted = heading_ + command_.yaw_rate * t_mid;
      step.yaw = previous.yaw + std::clamp(wrap_angle(wanted - previous.yaw), -p.max_step_yaw,
                                           p.max_step_yaw);
      const double step_time = interval_samples_ * T;
      stride_x = std::clamp(command_.forward * step_time, p.reachability.x_min,
                            p.reachability.x_max);
      stride_y = command_.lateral * step_time;
    } else {
      step.yaw = previous.yaw;  // stopping: parallel to the support foot
    }
    // Nominal position: the regularisation target of a step that no instant uses.
    const Box2d& reach = p.reachability;
    const double lateral =
        side > 0 ? std::clamp(p.standing_feet_distance + stride_y, reach.y_min, reach.y_max)
                 : std::clamp(-p.standing_feet_distance + stride_y, -reach.y_max, -reach.y_min);
    if (parking() && j == 1) {
      step = parking_pose();
    } else {
      step.position = previous.position + rotate(previous.yaw, Eigen::Vector2d(stride_x, lateral));
    }
    previous = step;
  }
}

void HerdtPatternGenerator::build_horizon() {
  const int N = parameters_.horizon;
  const double T = parameters_.sampling_period;
  for (int i = 1; i <= N; ++i) {
    InstantSupport& instant = instants_[static_cast<std::size_t>(i - 1)];
    const int offset = interval_elapsed_ + i;
    instant = InstantSupport{};
    if (mode_ == Mode::standing) {
      instant.double_fixed = true;
    } else if (offset <= interval_length_) {
      instant.double_fixed = first_interval_ && offset < interval_ds_samples_;
    } else if (parking()) {
      instant.double_fixed = true;
    } else {
      instant.step = std::min(num_steps_, 1 + (offset - interval_length_ - 1) / interval_samples_);
    }
    // Velocity reference (eq. 17) in the world, along the predicted heading.
    if (mode_ == Mode::walking) {
      const double heading = heading_ + command_.yaw_rate * i * T;
      const Eigen::Vector2d v = rotate(heading, Eigen::Vector2d(command_.forward, command_.lateral));
      vref_x_(i - 1) = v.x();
      vref_y_(i - 1) = v.y();
    } else {
      vref_x_(i - 1) = vref_y_(i - 1) = 0.0;
    }
  }
}

void HerdtPatternGenerator::build_qp() {
  const PatternGeneratorParameters& p = parameters_;
  const int N = p.horizon, M = num_steps_;
  const int jx = 0, jy = N, fx = 2 * N, fy = 2 * N + M;  // variable offsets
  // Walking: the velocity averaged over a window (the sway is free); standing and stopping:
  // the instantaneous velocity, which the averaged cost regulates too loosely to hold still,
  // and a stronger ZMP centring, without which the CoM may come to rest on a support edge.
  const bool walking_cost = mode_ == Mode::walking;
  const double beta = walking_cost ? p.zmp_weight : p.standing_zmp_weight;

  // ZMP references (eqs. 18-19): U selects the previewed step of each instant; the constant
  // part holds the fixed feet and the box centre's offset from the sole frame.
  U_.setZero();
  FootPose pair_left, pair_right;
  fixed_pair(pair_left, pair_right);
  for (int i = 0; i < N; ++i) {
    const InstantSupport& instant = instants_[static_cast<std::size_t>(i)];
    Eigen::Vector2d z;
    if (instant.double_fixed) {
      z = (box_center_world(Foot::left, pair_left) + box_center_world(Foot::right, pair_right)) /
          2.0;
    } else if (instant.step == 0) {
      z = box_center_world(step_foot(0), step_pose(0));
    } else {
      const FootPose& pose = planned_[static_cast<std::size_t>(instant.step)];
      z = box_center_world(step_foot(instant.step), pose) - pose.position;
      U_(i, instant.step - 1) = 1.0;
    }
    zref_const_x_(i) = z.x();
    zref_const_y_(i) = z.y();
  }

  // Hessian: blockdiag over x and y of [jerk_hessian, -beta Pzu^T U; ., beta U^T U].
  H_.setZero();
  const Eigen::MatrixXd& jerk_hessian = walking_cost ? jerk_hessian_walk_ : jerk_hessian_stand_;
  H_.block(jx, jx, N, N) = jerk_hessian;
  H_.block(jy, jy, N, N) = jerk_hessian;
  H_.block(fx, jx, M, N).noalias() = -beta * U_.transpose() * Pzu_;
  H_.block(fy, jy, M, N) = H_.block(fx, jx, M, N);
  H_.block(jx, fx, N, M) = H_.block(fx, jx, M, N).transpose();
  H_.block(jy, fy, N, M) = H_.block(fx, jx, M, N).transpose();
  H_.block(fx, fx, M, M).noalias() = beta * U_.transpose() * U_;
  H_.block(fy, fy, M, M) = H_.block(fx, fx, M, M);

  // Gradient.
  for (int axis = 0; axis < 2; ++axis) {
    const Eigen::Vector3d& state = axis == 0 ? state_x_ : state_y_;
    const Eigen::VectorXd& vref = axis == 0 ? vref_x_ : vref_y_;
    const Eigen::VectorXd& zconst = axis == 0 ? zref_const_x_ : zref_const_y_;
    const int j0 = axis == 0 ? jx : jy, f0 = axis == 0 ? fx : fy;
    work_n_.noalias() = Pvs_ * state;
    work_n_ -= vref;
    if (walking_cost) {
      g_.segment(j0, N).noalias() =
          p.instantaneous_velocity_weight * Pvu_.transpose() * work_n_;
      work_n_.noalias() = Avs_ * state;
      work_n_ -= vref;
      g_.segment(j0, N).noalias() += p.velocity_weight * Avu_.transpose() * work_n_;
    } else {
      g_.segment(j0, N).noalias() = p.velocity_weight * Pvu_.transpose() * work_n_;
    }
    work_n_.noalias() = Pzs_ * state;
    work_n_ -= zconst;
    g_.segment(j0, N).noalias() += beta * Pzu_.transpose() * work_n_;
    g_.segment(f0, M).noalias() = -beta * U_.transpose() * work_n_;
  }
  // A step that no instant uses keeps its nominal position (tiny pull: H stays definite).
  for (int j = 1; j <= M; ++j) {
    if (H_(fx + j - 1, fx + j - 1) > 0.0) continue;
    const Eigen::Vector2d& nominal = planned_[static_cast<std::size_t>(j)].position;
    H_(fx + j - 1, fx + j - 1) = H_(fy + j - 1, fy + j - 1) = beta;
    g_(fx + j - 1) = -beta * nominal.x();
    g_(fy + j - 1) = -beta * nominal.y();
  }

  // ZMP in the support box (eq. 20), two two-sided rows per instant in the support's frame:
  //   R(yaw)^T (z_i - p) in box, z_i = Pzs_i state + Pzu_i jerks (and likewise the capture
  // point at the end of the horizon when enabled).
  C_in_.setZero();
  auto support_rows = [&](int ra, const auto& jerk_row, int count, double state_x,
                          double state_y, const InstantSupport& instant) {
    FootPose frame;
    Box2d box;
    bool variable = false;
    if (instant.double_fixed) {
      frame = pair_right;
      box = double_support_box(pair_left, pair_right);
    } else {
      frame = step_pose(instant.step);
      box = zmp_box(step_foot(instant.step));
      variable = instant.step > 0;
    }
    const double c = std::cos(frame.yaw), s = std::sin(frame.yaw);
    const int rb = ra + 1;
    C_in_.row(ra).segment(jx, count) = c * jerk_row.head(count);
    C_in_.row(ra).segment(jy, count) = s * jerk_row.head(count);
    C_in_.row(rb).segment(jx, count) = -s * jerk_row.head(count);
    C_in_.row(rb).segment(jy, count) = c * jerk_row.head(count);
    double const_a = c * state_x + s * state_y, const_b = -s * state_x + c * state_y;
    if (variable) {
      const int j = instant.step - 1;
      C_in_(ra, fx + j) = -c;
      C_in_(ra, fy + j) = -s;
      C_in_(rb, fx + j) = s;
      C_in_(rb, fy + j) = -c;
    } else {
      const_a -= c * frame.position.x() + s * frame.position.y();
      const_b -= -s * frame.position.x() + c * frame.position.y();
    }
    lower_(ra) = box.x_min - const_a;
    upper_(ra) = box.x_max - const_a;
    lower_(rb) = box.y_min - const_b;
    upper_(rb) = box.y_max - const_b;
  };
  for (int i = 0; i < N; ++i)
    support_rows(2 * i, Pzu_.row(i), i + 1, Pzs_.row(i).dot(state_x_),
                 Pzs_.row(i).dot(state_y_), instants_[static_cast<std::size_t>(i)]);
  if (capture_rows_) {
    const int rc = 2 * N + 2 * M;
    support_rows(rc, capture_u_, N, capture_s_.dot(state_x_), capture_s_.dot(state_y_),
                 instants_[static_cast<std::size_t>(N - 1)]);
    for (int k = 0; k < 2; ++k) {
      capture_bounds_[static_cast<std::size_t>(k)] = {lower_(rc + k), upper_(rc + k)};
      if (!p.capture_point_constraint) {
        lower_(rc + k) = -std::numeric_limits<double>::infinity();
        upper_(rc + k) = std::numeric_limits<double>::infinity();
      }
    }
  }

  // Reachability of step j in the frame of step j - 1 (yaws known): a rotated box.
  const Box2d& reach = p.reachability;
  for (int j = 1; j <= M; ++j) {
    const FootPose previous = step_pose(j - 1);
    const double c = std::cos(previous.yaw), s = std::sin(previous.yaw);
    const int ra = 2 * N + 2 * (j - 1), rb = ra + 1;
    C_in_(ra, fx + j - 1) = c;
    C_in_(ra, fy + j - 1) = s;
    C_in_(rb, fx + j - 1) = -s;
    C_in_(rb, fy + j - 1) = c;
    double const_a = 0.0, const_b = 0.0;
    if (j == 1) {
      const_a = -(c * previous.position.x() + s * previous.position.y());
      const_b = -(-s * previous.position.x() + c * previous.position.y());
    } else {
      C_in_(ra, fx + j - 2) = -c;
      C_in_(ra, fy + j - 2) = -s;
      C_in_(rb, fx + j - 2) = s;
      C_in_(rb, fy + j - 2) = -c;
    }
    const bool left = step_foot(j) == Foot::left;
    lower_(ra) = reach.x_min - const_a;
    upper_(ra) = reach.x_max - const_a;
    lower_(rb) = (left ? reach.y_min : -reach.y_max) - const_b;
    upper_(rb) = (left ? reach.y_max : -reach.y_min) - const_b;
  }

  // The landing target near touch-down stays where it is (the swing foot is almost there).
  if (landing_frozen_) {
    C_eq_.setZero();
    C_eq_(0, fx) = 1.0;
    C_eq_(1, fy) = 1.0;
    d_eq_ = planned_[1].position;
  }

  // Warm start: the last active set shifted by one instant (and by one step on landing).
  const int n_in = num_inequalities_;
  for (int r = 0; r < n_in; ++r) warm_rows_[static_cast<std::size_t>(r)] = RowStatus::inactive;
  if (have_last_rows_) {
    for (int r = 0; r + 2 < 2 * N; ++r)
      warm_rows_[static_cast<std::size_t>(r)] = last_rows_[static_cast<std::size_t>(r + 2)];
    const int shift = interval_changed_ ? 2 : 0;
    for (int r = 2 * N; r + shift < 2 * N + 2 * M; ++r)
      warm_rows_[static_cast<std::size_t>(r)] = last_rows_[static_cast<std::size_t>(r + shift)];
    for (int r = 2 * N + 2 * M; r < n_in; ++r)
      warm_rows_[static_cast<std::size_t>(r)] = last_rows_[static_cast<std::size_t>(r)];
  }
}

bool HerdtPatternGenerator::search_flat_step(FootPose& step, std::size_t& from) const {
  const Foot foot = step_foot(1);
  FootPose candidate = step;
  // Candidates must stay reachable from the support foot (the QP's bounds on step 1).
  const FootPose support = step_pose(0);
  const Box2d& reach = parameters_.reachability;
  const bool left = foot == Foot::left;
  for (; from < search_offsets_.size(); ++from) {
    candidate = step;
    candidate.position += rotate(step.yaw, search_offsets_[from]);
    const Eigen::Vector2d relative = rotate(-support.yaw, candidate.position - support.position);
    const double lateral = left ? relative.y() : -relative.y();
    if (relative.x() < reach.x_min || relative.x() > reach.x_max || lateral < reach.y_min || lateral > reach.y_max)
      continue;
    if (ground_->place(candidate, foot)) {
      step = candidate;
      ++from;   // the next search goes on after it
      return true;
    }
  }
  return false;
}

bool HerdtPatternGenerator::solve_with_step(const Eigen::Vector2d& position) {
  const int N = parameters_.horizon, M = num_steps_;
  C_eq_.setZero();
  C_eq_(0, 2 * N) = 1.0;
  C_eq_(1, 2 * N + M) = 1.0;
  d_eq_ = position;
  solver_.clear_warm_start();
  for (int r = 0; r < num_inequalities_; ++r)
    if (last_rows_[static_cast<std::size_t>(r)] != RowStatus::inactive)
      solver_.set_warm_start(r, last_rows_[static_cast<std::size_t>(r)]);
  // The moved step's plan must stay catchable: the capture point at the end of the horizon
  // in the last support (a step moved far puts the ZMP away from the CoM, which it then
  // pushes the other way).
  const int rc = 2 * N + 2 * M;
  for (int k = 0; k < 2; ++k) {
    lower_(rc + k) = capture_bounds_[static_cast<std::size_t>(k)][0];
    upper_(rc + k) = capture_bounds_[static_cast<std::size_t>(k)][1];
  }
  const bool optimal = solver_.solve(H_, g_, C_eq_, d_eq_, C_in_, lower_, upper_) == QpStatus::optimal;
  if (!parameters_.capture_point_constraint) {
    for (int k = 0; k < 2; ++k) {
      lower_(rc + k) = -std::numeric_limits<double>::infinity();
      upper_(rc + k) = std::numeric_limits<double>::infinity();
    }
  }
  return optimal;
}

bool HerdtPatternGenerator::move_step_off_edge() {
  if (!ground_ || search_offsets_.empty()) return false;
  // The nearest flat places first; the first whose plan is feasible and catchable is kept.
  std::size_t from = 0;
  bool moved = false;
  for (int tries = 0; tries < kMaxStepMoves && !moved; ++tries) {
    FootPose candidate = planned_[1];
    if (!search_flat_step(candidate, from)) break;
    moved = solve_with_step(candidate.position);
  }
  if (!moved) {
    ++unplaceable_steps_;
    return false;
  }
  ++moved_steps_;
  solution_ = solver_.x();
  previous_solution_ = solution_;
  for (int r = 0; r < num_inequalities_; ++r)
    last_rows_[static_cast<std::size_t>(r)] = solver_.inequality_status(r);
  jerk_x_ = solution_(0);
  jerk_y_ = solution_(parameters_.horizon);
  return true;
}

QpStatus HerdtPatternGenerator::solve_qp(bool warm_start) {
  solver_.clear_warm_start();
  if (warm_start) {
    for (int r = 0; r < num_inequalities_; ++r)
      if (warm_rows_[static_cast<std::size_t>(r)] != RowStatus::inactive)
        solver_.set_warm_start(r, warm_rows_[static_cast<std::size_t>(r)]);
  }
  const int n_eq = landing_frozen_ ? 2 : 0;
  return solver_.solve(H_, g_, C_eq_.topRows(n_eq), d_eq_.head(n_eq), C_in_, lower_, upper_);
}

hqp::QpStatus HerdtPatternGenerator::solve_current_sample(bool warm_start) {
  return solve_qp(warm_start);
}

void HerdtPatternGenerator::apply_fallback() {
  // Keep the previous plan, shifted by one sample: no jump in the jerk or the steps.
  const int N = parameters_.horizon, M = num_steps_;
  ++failed_solves_;
  ++samples_since_success_;
  have_last_rows_ = false;
  for (int axis = 0; axis < 2; ++axis) {
    const int j0 = axis * N;
    for (int i = 0; i + 1 < N; ++i) solution_(j0 + i) = previous_solution_(j0 + i + 1);
    solution_(j0 + N - 1) = 0.0;
  }
  for (int k = 0; k < 2 * M; ++k) solution_(2 * N + k) = previous_solution_(2 * N + k);
  if (interval_changed_) {
    for (int axis = 0; axis < 2; ++axis)
      for (int j = 0; j + 1 < M; ++j)
        solution_(2 * N + axis * M + j) = previous_solution_(2 * N + axis * M + j + 1);
  }
  previous_solution_ = solution_;
  if (samples_since_success_ >= N) {
    // The plan is used up: bring the acceleration to zero within one sample.
    const double T = parameters_.sampling_period;
    jerk_x_ = -state_x_(2) / T;
    jerk_y_ = -state_y_(2) / T;
    sample_.mpc_status = MpcStatus::fallback_damped;
  } else {
    jerk_x_ = solution_(0);
    jerk_y_ = solution_(N);
    sample_.mpc_status = MpcStatus::fallback_shifted;
  }
}

const WalkingSample& HerdtPatternGenerator::update() {
  const int N = parameters_.horizon;
  sample_.sample_boundary = tick_in_sample_ == 0;
  if (tick_in_sample_ == 0) {
    start_sample();
    landing_frozen_ = landing_frozen();
    plan_orientations();
    build_horizon();
    build_qp();
    const QpStatus status = solve_qp(true);
    if (status == QpStatus::optimal) {
      solution_ = solver_.x();
      previous_solution_ = solution_;
      for (int r = 0; r < num_inequalities_; ++r)
        last_rows_[static_cast<std::size_t>(r)] = solver_.inequality_status(r);
      have_last_rows_ = true;
      samples_since_success_ = 0;
      jerk_x_ = solution_(0);
      jerk_y_ = solution_(N);
      sample_.mpc_status = MpcStatus::optimal;
    } else {
      apply_fallback();
    }
    if (mode_ != Mode::standing) {
      const bool flat = take_planned_steps();
      // The next step off an edge: pinned where its sole rests flat, the MPC solved again.
      if (!flat && status == QpStatus::optimal && !landing_frozen_ && !parking() && move_step_off_edge())
        take_planned_steps();
    }
  }
  fill_sample();
  integrate(parameters_.control_period);
  ++ticks_;
  time_ = start_time_ + static_cast<double>(ticks_) * parameters_.control_period;
  if (++tick_in_sample_ == ticks_per_sample_) tick_in_sample_ = 0;
  return sample_;
}

void HerdtPatternGenerator::integrate(double dt) {
  // Exact solution of eq. 13 over dt with the jerk held.
  auto advance = [dt](Eigen::Vector3d& s, double jerk) {
    s(0) += dt * (s(1) + dt * (s(2) / 2.0 + dt * jerk / 6.0));
    s(1) += dt * (s(2) + dt * jerk / 2.0);
    s(2) += dt * jerk;
  };
  advance(state_x_, jerk_x_);
  advance(state_y_, jerk_y_);
  if (mode_ == Mode::walking) heading_ += command_.yaw_rate * dt;
}

void HerdtPatternGenerator::fill_sample() {
  const PatternGeneratorParameters& p = parameters_;
  const double T = p.sampling_period, h_g = p.com_height / p.gravity;
  WalkingSample& out = sample_;
  out.time = time_;
  const double in_interval = interval_elapsed_ * T + tick_in_sample_ * p.control_period;
  const double ds_time = interval_ds_samples_ * T, length = interval_length_ * T;
  // Where the swinging (or next) foot lands: the parking step or the next planned one.
  const FootPose landing = mode_ == Mode::standing ? FootPose{} : parking() ? parking_pose() : planned_[1];
  const Eigen::Vector3d level = ground_level(in_interval, ds_time, length, landing.z);
  out.com_position << state_x_(0), state_y_(0), level[0] + p.com_height;
  out.com_velocity << state_x_(1), state_y_(1), level[1];
  out.com_acceleration << state_x_(2), state_y_(2), level[2];
  out.zmp << state_x_(0) - h_g * state_x_(2), state_y_(0) - h_g * state_y_(2);
  out.walking = mode_ != Mode::standing;
  out.left_foot = FootReference{left_, 0.0, true};
  out.right_foot = FootReference{right_, 0.0, true};
  out.num_planned_steps = 0;
  out.has_swing_target = false;
  if (mode_ == Mode::standing) {
    out.phase = SupportPhase::double_support;
    out.phase_time_left = std::numeric_limits<double>::infinity();
    return;
  }
  const Foot swing = other(support_foot_);
  const double sample_time = time_ - tick_in_sample_ * p.control_period;
  const int left_samples = interval_length_ - interval_elapsed_;
  out.has_swing_target = true;
  out.swing_target = PlannedStep{swing, landing,
                                 time_ + interval_time_left()};
  for (int j = 1; j <= num_steps_; ++j) {
    if (left_samples + (j - 1) * interval_samples_ >= p.horizon) break;
    if (parking() && j > 1) break;
    out.planned_steps[static_cast<std::size_t>(out.num_planned_steps++)] = PlannedStep{
        step_foot(j), j == 1 ? out.swing_target.pose : planned_[static_cast<std::size_t>(j)],
        sample_time + (left_samples + (j - 1) * interval_samples_) * T};
  }
  if (in_interval < ds_time - 1e-12) {
    out.phase = SupportPhase::double_support;
    out.phase_time_left = ds_time - in_interval;
    return;
  }
  out.phase = support_foot_ == Foot::left ? SupportPhase::left_support
                                          : SupportPhase::right_support;
  out.phase_time_left = length - in_interval;
  // Swing foot: smooth interpolation from its lift-off pose to the current landing target,
  // with a height bump; the task stack may ignore it and use the landing target only.
  const double sigma = std::clamp((in_interval - ds_time) / (length - ds_time), 0.0, 1.0);
  const double s = smooth_step(sigma);
  FootReference& foot = swing == Foot::left ? out.left_foot : out.right_foot;
  const FootPose& target = out.swing_target.pose;
  foot.pose.position = foot.pose.position + s * (target.position - foot.pose.position);
  foot.pose.yaw = foot.pose.yaw + s * wrap_angle(target.yaw - foot.pose.yaw);
  foot.pose.z = foot.pose.z + s * (target.z - foot.pose.z);
  foot.height = p.step_height * 16.0 * sigma * sigma * (1.0 - sigma) * (1.0 - sigma);
  foot.in_contact = false;
}

Eigen::Vector3d HerdtPatternGenerator::ground_level(double in_interval, double ds_time, double length,
                                                    double landing_z) const {
  // The mean of the two soles' heights: in double support both stand; over a single support
  // the swing foot's share moves from its lift-off height to its landing height (smooth_step:
  // no jump in the CoM's vertical velocity or acceleration at lift-off and touch-down).
  if (mode_ == Mode::standing) return Eigen::Vector3d(0.5 * (left_.z + right_.z), 0.0, 0.0);
  const FootPose& support = step_pose(0);
  const FootPose& lift = support_foot_ == Foot::left ? right_ : left_;
  const double from = 0.5 * (support.z + lift.z), change = 0.5 * (landing_z - lift.z);
  const double duration = length - ds_time;
  if (change == 0.0 || in_interval < ds_time || !(duration > 0.0)) return Eigen::Vector3d(from, 0.0, 0.0);
  const double s = std::clamp((in_interval - ds_time) / duration, 0.0, 1.0);
  const double rate = 30.0 * s * s * (1.0 - s) * (1.0 - s) / duration;
  const double curvature = 60.0 * s * (1.0 - s) * (1.0 - 2.0 * s) / (duration * duration);
  return Eigen::Vector3d(from + smooth_step(s) * change, rate * change, curvature * change);
}

}  // namespace foothold::walking
