#include "foothold/stack/walking_stack.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace foothold::stack {

namespace {

constexpr double kInfinity = std::numeric_limits<double>::infinity();
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

double yaw_of(const Eigen::Matrix3d& R) { return std::atan2(R(1, 0), R(0, 0)); }

// Rotation vector of R_error = R * R_target^T (world axes): the PD drives it to zero.
Eigen::Vector3d orientation_error(const Eigen::Matrix3d& R, const Eigen::Matrix3d& R_target) {
  const Eigen::AngleAxisd aa(R * R_target.transpose());
  return aa.angle() * aa.axis();
}

void require(bool ok, const std::string& message) {
  if (!ok) throw std::invalid_argument(message);
}

}  // namespace

const char* to_string(FootMode mode) {
  switch (mode) {
    case FootMode::support: return "support";
    case FootMode::swing: return "swing";
    case FootMode::landing: return "landing";
  }
  return "?";
}

void WalkingStackParameters::validate() const {
  auto positive = [](double value, const char* name) {
    require(std::isfinite(value) && value > 0.0, std::string("parameter '") + name + "' must be > 0");
  };
  auto non_negative = [](double value, const char* name) {
    require(std::isfinite(value) && value >= 0.0, std::string("parameter '") + name + "' must be >= 0");
  };
  positive(kp_com, "kp_com");
  positive(kp_waist, "kp_waist");
  positive(kp_foot_orientation, "kp_foot_orientation");
  positive(kp_extreme, "kp_extreme");
  non_negative(extreme_depth, "extreme_depth");
  non_negative(kv_posture, "kv_posture");
  non_negative(friction, "friction");
  non_negative(step_height, "step_height");
  non_negative(hold_below, "hold_below");
  non_negative(landing_velocity, "landing_velocity");
  positive(descent_velocity, "descent_velocity");
  non_negative(contact_damping, "contact_damping");
  non_negative(release_time, "release_time");
  positive(force_ramp_time, "force_ramp_time");
  positive(unload_time, "unload_time");
  positive(sole_tolerance, "sole_tolerance");
  for (const auto& c : sole_corners)
    require(c.allFinite(), "parameter 'sole_corners' has a non-finite value");
  positive(min_support_area, "min_support_area");
  require(!std::isnan(min_center_depth), "parameter 'min_center_depth' must not be NaN");
  {
    std::vector<Eigen::Vector2d> corners(sole_corners.begin(), sole_corners.end());
    const double sole_area = convex_area(corners);
    require(min_support_area < sole_area, "parameter 'min_support_area' " + std::to_string(min_support_area) +
                                              " m^2 is not below the sole's area " + std::to_string(sole_area) +
                                              " m^2: no foot could ever stand");
    const double centre_depth = depth_inside(corners, Eigen::Vector2d::Zero());
    require(min_center_depth < centre_depth, "parameter 'min_center_depth' " + std::to_string(min_center_depth) +
                                                 " m is not below the depth of the ankle point in the whole sole " +
                                                 std::to_string(centre_depth) + " m: no foot could ever stand");
  }
  positive(rank_threshold, "rank_threshold");
  require(std::isfinite(sole_height), "parameter 'sole_height' must be finite");
}

WalkingStack::WalkingStack(const model::RobotModel& model, const WalkingStackParameters& parameters)
    : model_(model),
      p_(parameters),
      swing_{SwingFootTask(parameters.step_height, parameters.hold_below),
             SwingFootTask(parameters.step_height, parameters.hold_below)},
      dynamics_(parameters.rank_threshold) {
  p_.validate();
  data_ = model::make_data(model_);
  for (int f = 0; f < 2; ++f) {
    const std::string& name = p_.feet[static_cast<std::size_t>(f)];
    require(model_.hasFrame(name), "parameter 'feet': no link '" + name + "' in the robot");
    foot_frames_[static_cast<std::size_t>(f)] = model_.frameIndex(name);
  }
  require(model_.hasFrame(p_.waist), "parameter 'waist': no link '" + p_.waist + "' in the robot");
  waist_frame_ = model_.frameIndex(p_.waist);
  require(p_.posture.empty() || static_cast<int>(p_.posture.size()) == model_.nj(),
          "parameter 'posture' has " + std::to_string(p_.posture.size()) + " values, the robot " +
              std::to_string(model_.nj()) + " joints");
  for (int f = 0; f < 2; ++f) {
    auto& sole = soles_[static_cast<std::size_t>(f)];
    for (int i = 0; i < 4; ++i) {
      const Eigen::Vector2d& c = p_.sole_corners[static_cast<std::size_t>(i)];
      sole.extremes[static_cast<std::size_t>(i)] = Eigen::Vector2d(c.x(), f == 0 ? c.y() : -c.y());
    }
    auto& foot = feet_[static_cast<std::size_t>(f)];
    for (int i = 0; i < 4; ++i) foot.points.push_back(sole_corner(f, i));
    foot.seen = foot.points;
    foot.point_since.assign(4, -kInfinity);   // standing from the start: no ramp
    foot.in_solver.assign(4, 1);
    foot.point_missing_since.assign(4, kNaN);
    foot.first_case = ContactCase::support;
  }
  weight_ = model_.totalMass() * 9.81;
  const std::vector<double> damping =
      model::per_joint_values(p_.joint_damping, static_cast<std::size_t>(model_.nj()), "parameter 'joint_damping'");
  damping_ = Eigen::Map<const Eigen::VectorXd>(damping.data(), model_.nj());
  const int nv = model_.nv();
  q_.setZero(model_.nq());
  v_.setZero(nv);
  J_.resize(6, nv);
  // Capacities of the per-tick containers (a foot holds at most four points in the solver).
  problem_.levels.reserve(8);
  level_pool_.reserve(8);
  force_cap_.reserve(8);
  for (auto& body : bodies_) body.points.reserve(4);
  for (auto& points : reported_) points.reserve(64);   // a detector set holds at most 32
  plane_.reserve(64);
}

Eigen::Vector3d WalkingStack::sole_corner(int f, int i) const {
  const Eigen::Vector2d& c = soles_[static_cast<std::size_t>(f)].extremes[static_cast<std::size_t>(i)];
  return Eigen::Vector3d(c.x(), c.y(), p_.sole_height);
}

const model::SE3& WalkingStack::foot_placement(int f) const {
  return model::frame_placement(data_, foot_frames_[static_cast<std::size_t>(f)]);
}

int WalkingStack::contact_points() const {
  return feet_[0].solver_points() + feet_[1].solver_points();
}

Eigen::Vector3d WalkingStack::ankle_target(const Eigen::Isometry3d& sole_pose) const {
  return sole_pose.translation() - sole_pose.linear() * Eigen::Vector3d(0, 0, p_.sole_height);
}

void WalkingStack::add_point(int f, const Eigen::Vector3d& local, double time) {
  auto& foot = feet_[static_cast<std::size_t>(f)];
  for (const auto& p : foot.seen)
    if ((p - local).norm() < 1e-3) return;   // already known in this contact phase
  foot.seen.push_back(local);
  foot.points.push_back(local);
  foot.point_since.push_back(time);
  foot.point_missing_since.push_back(kNaN);
  foot.in_solver.push_back(0);
}

void WalkingStack::select_solver_points(double time) {
  for (auto& foot : feet_) {
    for (std::size_t i = 0; i < foot.points.size(); ++i) {
      const bool pivot = static_cast<int>(i) == foot.pivots[0] || static_cast<int>(i) == foot.pivots[1];
      const char in = foot.mode != FootMode::landing || pivot;
      if (in && !foot.in_solver[i]) foot.point_since[i] = time;
      foot.in_solver[i] = in;
    }
  }
}

void WalkingStack::keep_widest_points(int f) {
  // A dense sole sampling may report many points; four spanning the largest area carry the
  // same support polygon with fewer force variables (and keep the solver's size bounded).
  auto& foot = feet_[static_cast<std::size_t>(f)];
  const std::size_t n = foot.points.size();
  if (n <= 4) return;
  std::array<std::size_t, 4> best{0, 1, 2, 3};
  double best_score = -1.0;
  for (std::size_t a = 0; a < n; ++a)
    for (std::size_t b = a + 1; b < n; ++b)
      for (std::size_t c = b + 1; c < n; ++c)
        for (std::size_t d = c + 1; d < n; ++d) {
          const std::array<std::size_t, 4> pick{a, b, c, d};
          std::vector<Eigen::Vector2d> plane;
          double spread = 0.0;
          for (std::size_t i : pick) {
            plane.push_back(foot.points[i].head<2>());
            for (std::size_t j : pick) spread += (foot.points[i] - foot.points[j]).norm();
          }
          // Four that make a support first (area, holding the point below the ankle), then
          // area; on a line (no area) the most spread-out points.
          const double area = convex_area(plane);
          const bool support = area >= p_.min_support_area &&
                               depth_inside(plane, soles_[static_cast<std::size_t>(f)].center) >= p_.min_center_depth;
          const double score = (support ? 1.0 : 0.0) + area + 1e-6 * spread;
          if (score > best_score) best_score = score, best = pick;
        }
  std::vector<Eigen::Vector3d> points;
  std::vector<double> since, missing;
  std::vector<char> in_solver;
  for (std::size_t i : best) {
    points.push_back(foot.points[i]);
    since.push_back(foot.point_since[i]);
    missing.push_back(foot.point_missing_since[i]);
    in_solver.push_back(foot.in_solver[i]);
  }
  foot.points = std::move(points);
  foot.point_since = std::move(since);
  foot.point_missing_since = std::move(missing);
  foot.in_solver = std::move(in_solver);
}

ExtremeSelection WalkingStack::classify_points(int f) {
  auto& plane = plane_;   // kept: its capacity serves every tick
  plane.clear();
  for (const auto& p : feet_[static_cast<std::size_t>(f)].points) plane.push_back(p.head<2>());
  return select_extremes(soles_[static_cast<std::size_t>(f)], plane, 1e-3, p_.min_support_area,
                         p_.min_center_depth);
}

void WalkingStack::release_points(double time, const std::array<std::vector<Eigen::Vector3d>, 2>& reported) {
  // A point the detector has not reported for `release_time` left the terrain (the foot rolled
  // off an edge, or lifts): it leaves the solver, so that the solver never leans on a point the
  // robot no longer touches. A support left with fewer than 3 points rotates down again (IV-D).
  for (int f = 0; f < 2; ++f) {
    auto& foot = feet_[static_cast<std::size_t>(f)];
    // Only a foot that still touches somewhere has rolled off points; a foot the detector does
    // not see at all (bouncing, unloading before lift-off) keeps its contacts.
    if (foot.mode == FootMode::swing || p_.release_time <= 0.0) continue;
    if (reported[static_cast<std::size_t>(f)].empty()) {
      std::fill(foot.point_missing_since.begin(), foot.point_missing_since.end(), kNaN);
      continue;
    }
    bool released = false;
    for (std::size_t i = 0; i < foot.points.size();) {
      bool seen_now = false;
      for (const auto& r : reported[static_cast<std::size_t>(f)]) seen_now = seen_now || (r - foot.points[i]).norm() < 1e-3;
      if (seen_now || std::isnan(foot.point_missing_since[i])) foot.point_missing_since[i] = seen_now ? kNaN : time;
      if (!seen_now && time - foot.point_missing_since[i] >= p_.release_time) {
        for (std::size_t k = 0; k < foot.seen.size(); ++k)
          if ((foot.seen[k] - foot.points[i]).norm() < 1e-3) {
            foot.seen.erase(foot.seen.begin() + static_cast<std::ptrdiff_t>(k));
            break;
          }
        foot.points.erase(foot.points.begin() + static_cast<std::ptrdiff_t>(i));
        foot.point_since.erase(foot.point_since.begin() + static_cast<std::ptrdiff_t>(i));
        foot.point_missing_since.erase(foot.point_missing_since.begin() + static_cast<std::ptrdiff_t>(i));
        foot.in_solver.erase(foot.in_solver.begin() + static_cast<std::ptrdiff_t>(i));
        ++counters_.released_points;
        released = true;
        continue;
      }
      ++i;
    }
    if (released) {
      // The points still touching take over (a foot that rolled off an edge stands on what is
      // left under it), including those dropped earlier as not the widest: they enter with a
      // fresh force ramp, and keep_widest_points picks four of them again.
      for (const auto& r : reported[static_cast<std::size_t>(f)]) {
        bool known = false;
        for (const auto& p : foot.points) known = known || (p - r).norm() < 1e-3;
        if (known) continue;
        foot.points.push_back(r);
        foot.point_since.push_back(time);
        foot.point_missing_since.push_back(kNaN);
        foot.in_solver.push_back(0);
      }
      foot.seen = foot.points;
    }
    if (foot.mode == FootMode::support && !foot.points.empty()) {
      const ExtremeSelection now = classify_points(f);
      if (now.contact_case != ContactCase::support) {
        foot.mode = FootMode::landing;   // pivots: classified again once the points are pruned
        foot.selection = now;
      }
    }
  }
}

void WalkingStack::accept_contacts(double time, const std::vector<ObservedContact>* observed) {
  if (!observed) return;   // no detector: the assumed contacts stay
  const std::vector<ObservedContact>& contacts = *observed;
  auto& reported = reported_;
  for (auto& points : reported) points.clear();
  for (const auto& c : contacts) {
    const bool finite = c.local.allFinite() && (c.foot == 0 || c.foot == 1);
    bool on_sole = false;
    if (finite) {
      const auto& sole = soles_[static_cast<std::size_t>(c.foot)].extremes;
      const double x_min = std::min({sole[0].x(), sole[1].x(), sole[2].x(), sole[3].x()});
      const double x_max = std::max({sole[0].x(), sole[1].x(), sole[2].x(), sole[3].x()});
      const double y_min = std::min({sole[0].y(), sole[1].y(), sole[2].y(), sole[3].y()});
      const double y_max = std::max({sole[0].y(), sole[1].y(), sole[2].y(), sole[3].y()});
      const double tol = p_.sole_tolerance;
      on_sole = c.local.x() >= x_min - tol && c.local.x() <= x_max + tol && c.local.y() >= y_min - tol &&
                c.local.y() <= y_max + tol && std::abs(c.local.z() - p_.sole_height) <= tol;
    }
    if (!on_sole) {
      ++counters_.rejected_contacts;
      continue;
    }
    reported[static_cast<std::size_t>(c.foot)].push_back(c.local);
    auto& foot = feet_[static_cast<std::size_t>(c.foot)];
    if (foot.mode == FootMode::swing) {
      // Contacts count only once the foot comes down (second phase of the swing).
      if (!swing_[static_cast<std::size_t>(c.foot)].in_second_phase(time)) continue;
      const std::size_t before = foot.points.size();
      add_point(c.foot, c.local, time);
      if (foot.points.size() != before) foot.mode = FootMode::landing;
    } else {
      const std::size_t before = foot.points.size();
      add_point(c.foot, c.local, time);
      if (foot.mode == FootMode::landing && foot.points.size() != before && foot.selection.count() > 0) {
        // Section IV-D: the new contact removes the task of the closest extreme still selected.
        const auto& sole = soles_[static_cast<std::size_t>(c.foot)];
        const int closest = closest_selected_extreme(sole, foot.selection, c.local.head<2>());
        if (closest >= 0) foot.selection.bring_down[static_cast<std::size_t>(closest)] = false;
      }
    }
  }
  release_points(time, reported);
  for (int f = 0; f < 2; ++f) keep_widest_points(f);
  // A foot whose contacts just appeared: classify the landing; three points make a support.
  for (int f = 0; f < 2; ++f) {
    auto& foot = feet_[static_cast<std::size_t>(f)];
    if (foot.mode != FootMode::landing) continue;
    const ExtremeSelection now = classify_points(f);
    foot.pivots = now.pivots;
    if (foot.first_case == ContactCase::none) {
      foot.selection = now;
      foot.first_case = foot.selection.contact_case;
      if (foot.first_case == ContactCase::one_point) ++counters_.one_point_landings;
      if (foot.first_case == ContactCase::two_points_1_3 || foot.first_case == ContactCase::two_points_2_2)
        ++counters_.two_point_landings;
      if (foot.first_case == ContactCase::patch) ++counters_.patch_landings;
    }
    if (now.contact_case == ContactCase::support) {
      foot.mode = FootMode::support;
      foot.selection = ExtremeSelection{};
      if (foot.stepping) ++counters_.steps;
      foot.stepping = false;
    } else if (now.contact_case == ContactCase::patch || foot.selection.count() == 0) {
      // A patch's extremes follow its edge facing the centre as points are added; otherwise
      // every selected extreme was reached without a third point: select again.
      foot.selection = now;
    }
  }
}

void WalkingStack::start_swing(int f, double time, const WalkingTarget& target) {
  auto& foot = feet_[static_cast<std::size_t>(f)];
  const auto fi = static_cast<std::size_t>(f);
  foot.mode = FootMode::swing;
  foot.points.clear();
  foot.point_since.clear();
  foot.point_missing_since.clear();
  foot.in_solver.clear();
  foot.pivots = {-1, -1};
  foot.seen.clear();
  foot.stepping = true;
  foot.first_case = ContactCase::none;
  foot.selection = ExtremeSelection{};
  foot.target = ankle_target(target.landing[fi]);
  foot.target_yaw = yaw_of(target.landing[fi].linear());
  foot.t_lift = time;
  foot.t_land = std::max(target.landing_time[fi], time + 0.1);
  swing_[fi].start(foot_placement(f).translation, foot.target, foot.t_lift, foot.t_land);
}

void WalkingStack::update_modes(double time, const WalkingTarget* target) {
  const int previous = last_swing_phase_;
  last_swing_phase_ = target ? target->swing_foot : -1;
  if (!target) {
    pending_lift_ = -1;
    return;
  }
  const int f = target->swing_foot;
  if (f != previous) pending_lift_ = f;   // a new single support of the generator: a step
  if (f < 0 || f > 1) return;
  const auto fi = static_cast<std::size_t>(f);
  auto& foot = feet_[fi];
  if (pending_lift_ == f && foot.mode == FootMode::support && target->has_landing[fi]) {
    if (feet_[1 - fi].mode != FootMode::support) {
      if (!lift_postponed_) ++counters_.postponed_lifts;   // a late landing: wait for it
      lift_postponed_ = true;
      return;
    }
    lift_postponed_ = false;
    pending_lift_ = -1;
    start_swing(f, time, *target);
  } else if (foot.mode == FootMode::swing && target->has_landing[fi]) {
    // The generator may still move the landing (until its freeze window).
    foot.target = ankle_target(target->landing[fi]);
    foot.target_yaw = yaw_of(target->landing[fi].linear());
    swing_[fi].set_landing(foot.target);
  }
}

void WalkingStack::update(double time, const Eigen::VectorXd& q, const Eigen::VectorXd& v,
                          const WalkingTarget* target, const std::vector<ObservedContact>* contacts) {
  if (q.size() != model_.nq() || v.size() != model_.nv())   // the message built only when thrown
    throw std::invalid_argument("walking stack: q has " + std::to_string(q.size()) + " and v " +
                                std::to_string(v.size()) + " entries, the model " + std::to_string(model_.nq()) +
                                " and " + std::to_string(model_.nv()));
  if (!q.allFinite() || !v.allFinite()) throw std::invalid_argument("walking stack: non-finite robot state");
  q_ = q;
  v_ = v;
  model::forward_kinematics(model_, data_, q_, v_);
  if (!initialised_) {
    com_reference_ = model::center_of_mass(model_, data_);
    stand_point_ = com_reference_;
    waist_height_ = model::frame_placement(data_, waist_frame_).translation.z();
    posture_reference_ = p_.posture.empty()
                             ? Eigen::VectorXd(q_.tail(model_.nj()))
                             : Eigen::Map<const Eigen::VectorXd>(p_.posture.data(), model_.nj()).eval();
    initialised_ = true;
  }
  update_modes(time, target);
  accept_contacts(time, contacts);
  select_solver_points(time);
  build(time, target);
}

void WalkingStack::begin_level(const char* name) {
  finish_level();
  // Levels are taken from the pool of the previous ticks' levels: their names and matrices
  // keep their storage, so a tick with the same layout as the last one allocates nothing.
  // The level of the same name is taken (its sizes are likeliest to match).
  auto reused = std::find_if(level_pool_.begin(), level_pool_.end(),
                             [name](const hqp::HqpLevel& level) { return level.name == name; });
  if (reused == level_pool_.end()) {
    if (level_pool_.empty()) level_pool_.emplace_back();
    reused = level_pool_.end() - 1;
  }
  problem_.levels.push_back(std::move(*reused));
  level_pool_.erase(reused);
  problem_.levels.back().name = name;
  // Rows are staged in buffers sized once per problem size, then copied into the level
  // (growing the level's matrix row by row would copy it at every row).
  const Eigen::Index capacity = 2 * problem_.num_variables + 200;
  if (stage_A_.rows() < capacity || stage_A_.cols() != problem_.num_variables) {
    stage_A_.resize(capacity, problem_.num_variables);
    stage_lower_.resize(capacity);
    stage_upper_.resize(capacity);
  }
  staged_ = 0;
}

void WalkingStack::finish_level() {
  if (problem_.levels.empty()) return;
  hqp::HqpLevel& level = problem_.levels.back();
  level.A = stage_A_.topRows(staged_);
  level.lower = stage_lower_.head(staged_);
  level.upper = stage_upper_.head(staged_);
}

Eigen::Block<Eigen::MatrixXd, 1, Eigen::Dynamic, false> WalkingStack::new_row(double lower, double upper) {
  const Eigen::Index r = staged_++;
  if (r >= stage_A_.rows()) throw std::logic_error("walking stack: level staging capacity exceeded");
  stage_lower_[r] = lower;
  stage_upper_[r] = upper;
  auto row = stage_A_.row(r);
  row.setZero();
  return row;
}

void WalkingStack::add_row(const Eigen::Ref<const Eigen::RowVectorXd, 0, Eigen::InnerStride<>>& row_u,
                           const Eigen::Ref<const Eigen::RowVectorXd, 0, Eigen::InnerStride<>>& row_f, double lower,
                           double upper) {
  auto row = new_row(lower, upper);
  row.head(row_u.size()) = row_u;
  if (row_f.size() > 0) row.tail(row_f.size()) = row_f;
}

void WalkingStack::add_task(const Eigen::Ref<const Eigen::MatrixXd>& J, const Eigen::Ref<const Eigen::VectorXd>& drift,
                            const Eigen::Ref<const Eigen::VectorXd>& reference) {
  // Written straight into the level's rows: M u = rhs, the force columns zero.
  const Eigen::Index k = J.rows(), first = staged_;
  for (Eigen::Index i = 0; i < k; ++i) new_row(0.0, 0.0);
  if (task_rhs_.size() < k) task_rhs_.resize(k);
  auto rhs = task_rhs_.head(k);
  dynamics_.task_rows(J, drift, reference, stage_A_.block(first, 0, k, dynamics_.motion_dimension()), rhs);
  stage_lower_.segment(first, k) = rhs;
  stage_upper_.segment(first, k) = rhs;
}

void WalkingStack::build(double time, const WalkingTarget* target) {
  const int nv = model_.nv(), nj = model_.nj();
  const Eigen::MatrixXd& A = model::crba(model_, data_, q_);
  b_ = model::nonlinear_effects(model_, data_, q_, v_);
  b_.tail(nj) += damping_.cwiseProduct(v_.tail(nj));
  const Eigen::VectorXd& b = b_;

  // Contact bodies: one per foot (a foot without points brings no rows), their Jacobians and
  // (damped) drifts.
  for (int f = 0; f < 2; ++f) {
    const auto& foot = feet_[static_cast<std::size_t>(f)];
    ContactBody& body = bodies_[static_cast<std::size_t>(f)];
    body.points.clear();
    if (foot.points.empty()) continue;
    body.jacobian.resize(6, nv);
    const auto frame = foot_frames_[static_cast<std::size_t>(f)];
    model::frame_jacobian(model_, data_, frame, model::ReferenceFrame::LocalWorldAligned, body.jacobian);
    const model::Motion twist = model::frame_velocity(model_, data_, frame, model::ReferenceFrame::LocalWorldAligned);
    body.drift = model::frame_drift(model_, data_, frame, model::ReferenceFrame::LocalWorldAligned);
    // Damped contact: Jdot v + kd J v, so that the points' accelerations are -kd times their
    // velocities (X applied to the damped twist gives kd times each point's velocity).
    body.drift.head<3>() += p_.contact_damping * twist.linear;
    body.drift.tail<3>() += p_.contact_damping * twist.angular;
    body.angular_velocity = twist.angular;
    const Eigen::Matrix3d& R = foot_placement(f).rotation;
    for (std::size_t i = 0; i < foot.points.size(); ++i)
      if (foot.in_solver[i]) body.points.push_back(R * foot.points[i]);
  }
  dynamics_.compute(A, b, bodies_);
  const int nu = dynamics_.motion_dimension(), nf = dynamics_.contact_dimension();
  problem_.num_variables = nu + nf;
  for (auto& level : problem_.levels) level_pool_.push_back(std::move(level));
  problem_.levels.clear();

  // Normal force caps: ramps at contact creation and before lift-off.
  force_cap_.clear();
  for (int f = 0; f < 2; ++f) {
    const auto& foot = feet_[static_cast<std::size_t>(f)];
    double unload = 1.0;
    if (target && target->swing_foot < 0 && target->next_lift == f && feet_[1 - static_cast<std::size_t>(f)].mode == FootMode::support)
      unload = std::clamp(target->time_to_lift / p_.unload_time, 0.0, 1.0);
    for (std::size_t i = 0; i < foot.points.size(); ++i) {
      if (!foot.in_solver[i]) continue;
      const double since = foot.point_since[i];
      const double ramp = std::clamp((time - since) / p_.force_ramp_time, 0.0, 1.0);
      const double s = std::min(ramp, unload);
      force_cap_.push_back(s >= 1.0 ? kInfinity : std::max(s, 0.02) * weight_);
    }
  }

  // (7) the torque-free dynamics.
  dynamics_.dynamics_rows(M_u_, M_f_, rhs_);
  begin_level("dynamics");
  for (int i = 0; i < 6; ++i) add_row(M_u_.row(i), M_f_.row(i), rhs_[i], rhs_[i]);

  // (3) unilateral normal forces (world z: the paper's horizontal contacts), the friction
  // pyramid, the force caps and the torque limits of eq. (8).
  begin_level("contact_and_limits");
  for (int k = 0; k < nf / 3; ++k) {
    new_row(0.0, force_cap_[static_cast<std::size_t>(k)])[nu + 3 * k + 2] = 1.0;
    if (p_.friction > 0.0) {
      for (int axis = 0; axis < 2; ++axis) {
        for (double sign : {1.0, -1.0}) {
          auto cone = new_row(-kInfinity, 0.0);   // sign f_t - mu f_n <= 0
          cone[nu + 3 * k + axis] = sign;
          cone[nu + 3 * k + 2] = -p_.friction;
        }
      }
    }
  }
  dynamics_.torque_map(tau0_, T_u_, T_f_);
  if (p_.torque_limits) {
    for (int j = 0; j < nj; ++j) {
      const double limit = model_.joints()[static_cast<std::size_t>(j)].effort_limit;
      if (!(limit > 0.0) || !std::isfinite(limit)) continue;
      add_row(T_u_.row(j), T_f_.row(j), -limit - tau0_[j], limit - tau0_[j]);
    }
  }

  // CoM x, y: the generator's trajectory with its acceleration as feed-forward; without a
  // reference, the CoM is held (over the middle of the feet once a walk happened).
  com_ = model::center_of_mass(model_, data_);
  const auto& Jcom = model::com_jacobian(model_, data_);
  const Eigen::Vector3d com_drift = model::com_drift(model_, data_);
  const Eigen::Vector3d com_velocity = Jcom * v_;
  Eigen::Vector3d ref_v = Eigen::Vector3d::Zero(), ref_a = Eigen::Vector3d::Zero();
  if (target) {
    com_reference_ = target->com;
    ref_v = target->com_velocity;
    ref_a = target->com_acceleration;
    ever_walked_ = true;
  } else if (ever_walked_ && feet_[0].mode == FootMode::support && feet_[1].mode == FootMode::support) {
    const Eigen::Vector3d mid = 0.5 * (foot_placement(0).translation + foot_placement(1).translation);
    com_reference_.head<2>() = mid.head<2>();
  }
  {
    const double kp = p_.kp_com, kv = 2.0 * std::sqrt(kp);
    Eigen::Vector2d reference, drift;
    for (int k = 0; k < 2; ++k) {
      reference[k] = ref_a[k] - kp * (com_[k] - com_reference_[k]) - kv * (com_velocity[k] - ref_v[k]);
      drift[k] = com_drift[k];
    }
    begin_level("com");
    add_task(Jcom.topRows(2), drift, reference);
  }

  // Waist z, roll, pitch.
  {
    model::frame_jacobian(model_, data_, waist_frame_, model::ReferenceFrame::LocalWorldAligned, J_);
    const model::Vector6d drift6 = model::frame_drift(model_, data_, waist_frame_, model::ReferenceFrame::LocalWorldAligned);
    const model::Motion velocity = model::frame_velocity(model_, data_, waist_frame_, model::ReferenceFrame::LocalWorldAligned);
    const model::SE3& waist = model::frame_placement(data_, waist_frame_);
    // Roll/pitch error: the tilt of the waist's z axis (world x, y of z_waist x z).
    const Eigen::Vector3d tilt = waist.rotation.col(2).cross(Eigen::Vector3d::UnitZ());
    const double kp = p_.kp_waist, kv = 2.0 * std::sqrt(kp);
    // z, roll, pitch: rows 2, 3, 4 of the frame Jacobian, consecutive.
    Eigen::Vector3d drift, reference;
    drift << drift6[2], drift6[3], drift6[4];
    reference << -kp * (waist.translation.z() - waist_height_) - kv * velocity.linear.z(),
        kp * tilt.x() - kv * velocity.angular.x(), kp * tilt.y() - kv * velocity.angular.y();
    begin_level("waist");
    add_task(J_.middleRows(2, 3), drift, reference);
  }

  // Swing foot: eq. (24) on the ankle position (two phases), the sole level and turned to the
  // landing yaw; past the landing time without contact, it keeps coming down slowly.
  bool swing_level = false;
  for (int f = 0; f < 2; ++f) {
    const auto fi = static_cast<std::size_t>(f);
    const auto& foot = feet_[fi];
    if (foot.mode != FootMode::swing) continue;
    if (!swing_level) begin_level("swing_foot");
    swing_level = true;
    const auto frame = foot_frames_[fi];
    model::frame_jacobian(model_, data_, frame, model::ReferenceFrame::LocalWorldAligned, J_);
    const model::Vector6d drift = model::frame_drift(model_, data_, frame, model::ReferenceFrame::LocalWorldAligned);
    const model::Motion velocity = model::frame_velocity(model_, data_, frame, model::ReferenceFrame::LocalWorldAligned);
    const model::SE3& placement = foot_placement(f);
    Eigen::Vector3d linear;
    if (time < foot.t_land) {
      linear = swing_[fi].reference(time, placement.translation, velocity.linear);
    } else {
      const double kp = p_.kp_foot_orientation, kv = 2.0 * std::sqrt(kp);
      linear.head<2>() = -kp * (placement.translation.head<2>() - foot.target.head<2>()) - kv * velocity.linear.head<2>();
      linear.z() = -kv * (velocity.linear.z() + p_.descent_velocity);
    }
    const Eigen::Matrix3d R_target = Eigen::AngleAxisd(foot.target_yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    const double kp = p_.kp_foot_orientation, kv = 2.0 * std::sqrt(kp);
    const Eigen::Vector3d angular = -kp * orientation_error(placement.rotation, R_target) - kv * velocity.angular;
    model::Vector6d reference;
    reference << linear, angular;
    add_task(J_, drift, reference);
  }

  // Foot extremes (IV-D): the selected sole corners of a landing foot go down (z only).
  bool extreme_level = false;
  for (int f = 0; f < 2; ++f) {
    const auto fi = static_cast<std::size_t>(f);
    const auto& foot = feet_[fi];
    if (foot.mode != FootMode::landing) continue;
    const auto frame = foot_frames_[fi];
    const model::SE3& placement = foot_placement(f);
    const double ground = foot.target.z() + p_.sole_height;   // the generator's landing height
    for (int i = 0; i < 4; ++i) {
      if (!foot.selection.bring_down[static_cast<std::size_t>(i)]) continue;
      if (!extreme_level) begin_level("foot_extremes");
      extreme_level = true;
      const Eigen::Vector3d corner = sole_corner(f, i);
      auto& Jp = point_jacobian_;
      Jp.resize(3, nv);
      model::point_jacobian(model_, data_, frame, corner, Jp);
      const Eigen::Vector3d drift = model::point_drift(model_, data_, frame, corner);
      const Eigen::Vector3d position = placement.rotation * corner + placement.translation;
      const double z_velocity = Jp.row(2).dot(v_);
      // PD towards `extreme_depth` below the landing height, its velocity capped at
      // descent_velocity: a corner above a drop (the heel past an obstacle's edge) keeps coming
      // down at a bounded speed until it touches, instead of stopping at a height it guessed.
      const double kp = p_.kp_extreme, kv = 2.0 * std::sqrt(kp);
      const double velocity_target =
          std::clamp(-(kp / kv) * (position.z() - (ground - p_.extreme_depth)), -p_.descent_velocity, p_.descent_velocity);
      const Eigen::Matrix<double, 1, 1> reference(-kv * (z_velocity - velocity_target)), drift_z(drift.z());
      add_task(Jp.middleRows(2, 1), drift_z, reference);
    }
  }

  // Posture: qdd_a = -Kp (q - q_ref) - Kv qd on the actuated joints, Kp = Kv^2 / 4.
  dynamics_.acceleration_map(qdd_, M_);
  begin_level("posture");
  {
    const double kv = p_.kv_posture, kp = 0.25 * kv * kv;
    for (int j = 0; j < nj; ++j) {
      const double reference = -kp * (q_[7 + j] - posture_reference_[j]) - kv * v_[6 + j];
      const double value = reference - qdd_[6 + j];
      new_row(value, value).head(nu) = M_.row(6 + j);
    }
  }

  finish_level();
  // Output maps: eq. (8) torques, eq. (10) accelerations of the actuated joints.
  T_.resize(nj, nu + nf);
  T_ << T_u_, T_f_;
  Q_.setZero(nj, nu + nf);
  Q_.leftCols(nu) = M_.bottomRows(nj);
  qdd0_ = qdd_.tail(nj);
}

}  // namespace foothold::stack
