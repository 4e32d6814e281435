#include "foothold/stack/walking_stack.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace foothold::stack {

namespace {


void require(bool ok, const std::string& message) {
  if (!ok) throw std::invalid_argument(message);
}

/// The soles of both feet: foot 0's corners as given, foot 1's mirrored in y.
std::array<SoleGeometry, 2> make_soles(const WalkingStackParameters& p) {
  std::array<SoleGeometry, 2> soles;
  for (int f = 0; f < 2; ++f)
    for (int i = 0; i < 4; ++i) {
      const Eigen::Vector2d& c = p.sole_corners[static_cast<std::size_t>(i)];
      soles[static_cast<std::size_t>(f)].extremes[static_cast<std::size_t>(i)] =
          Eigen::Vector2d(c.x(), f == 0 ? c.y() : -c.y());
    }
  return soles;
}

}  // namespace

void WalkingStackParameters::take_robot(const model::RobotDescription& robot, const std::string& feet_links,
                                        const std::string& waist_link, const std::vector<double>& sole_box) {
  const std::vector<std::string> names = model::described_feet(robot, feet_links);
  if (names.size() != 2) throw std::invalid_argument("parameter 'feet': give two links, right then left");
  feet = {names[0], names[1]};
  waist = model::described_waist(robot, waist_link);
  // The sole every component uses (model::foot_sole), the right foot's; the stack mirrors it.
  const model::SoleBox sole = model::foot_sole(robot.urdf, names, model::described_sole(robot, sole_box));
  if (!sole.axis_aligned())
    throw std::invalid_argument("the sole box of '" + names[0] + "' is rotated in the foot frame; the stack "
                                "needs an axis-aligned sole");
  sole_corners = sole.corners();
  sole_height = sole.height();
}

void WalkingStackParameters::validate() const {
  auto positive = [](double value, const char* name) {
    require(std::isfinite(value) && value > 0.0, std::string("parameter '") + name + "' must be > 0");
  };
  auto non_negative = [](double value, const char* name) {
    require(std::isfinite(value) && value >= 0.0, std::string("parameter '") + name + "' must be >= 0");
  };
  require(!feet[0].empty() && !feet[1].empty(), "parameter 'feet' is empty: give the right and left foot links");
  require(!waist.empty(), "parameter 'waist' is empty: give the waist link");
  positive(kp_com, "kp_com");
  positive(kp_waist, "kp_waist");
  positive(kp_foot_orientation, "kp_foot_orientation");
  positive(kp_extreme, "kp_extreme");
  non_negative(extreme_depth, "extreme_depth");
  non_negative(kv_posture, "kv_posture");
  non_negative(friction, "friction");
  non_negative(step_height, "step_height");
  non_negative(hold_below, "hold_below");
  positive(descent_velocity, "descent_velocity");
  non_negative(contact_damping, "contact_damping");
  non_negative(release_time, "release_time");
  positive(force_ramp_time, "force_ramp_time");
  positive(unload_time, "unload_time");
  positive(sole_tolerance, "sole_tolerance");
  for (const auto& c : sole_corners)
    require(c.allFinite(), "parameter 'sole_corners' has a non-finite value");
  require(!(sole_corners[0] == sole_corners[1] && sole_corners[1] == sole_corners[2]),
          "parameter 'sole_corners' is not set (take_robot() sets it from the robot description)");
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
  require(std::isfinite(sole_height), "parameter 'sole_height' is not set or not finite (take_robot() sets it)");
}

WalkingStack::WalkingStack(const model::RobotModel& model, const WalkingStackParameters& parameters)
    : model_(model),
      p_(parameters),
      soles_(make_soles(parameters)),
      supervisor_(p_, soles_),
      dynamics_(parameters.rank_threshold) {
  p_.validate();
  data_ = model::make_data(model_);
  for (int f = 0; f < 2; ++f) {
    const std::string& name = p_.feet[static_cast<std::size_t>(f)];
    require(model_.has_frame(name), "parameter 'feet': no link '" + name + "' in the robot");
    foot_frames_[static_cast<std::size_t>(f)] = model_.frame_index(name);
  }
  require(model_.has_frame(p_.waist), "parameter 'waist': no link '" + p_.waist + "' in the robot");
  waist_frame_ = model_.frame_index(p_.waist);
  require(p_.posture.empty() || static_cast<int>(p_.posture.size()) == model_.nj(),
          "parameter 'posture' has " + std::to_string(p_.posture.size()) + " values, the robot " +
              std::to_string(model_.nj()) + " joints");
  weight_ = model_.total_mass() * 9.81;
  const std::vector<double> damping =
      model::per_joint_values(p_.joint_damping, static_cast<std::size_t>(model_.nj()), "parameter 'joint_damping'");
  damping_ = Eigen::Map<const Eigen::VectorXd>(damping.data(), model_.nj());
  q_.setZero(model_.nq());
  v_.setZero(model_.nv());
  // Capacities of the per-tick containers (a foot holds at most four points in the solver).
  problem_.levels.reserve(8);
  for (auto& body : bodies_) body.points.reserve(4);
  make_tasks();
}

void WalkingStack::make_tasks() {
  const int nv = model_.nv();
  dynamics_task_ = std::make_unique<tasks::Dynamics>();
  contact_forces_ = std::make_unique<tasks::ContactForces>(p_.friction, p_.force_ramp_time, p_.unload_time, weight_);
  torque_limits_ = std::make_unique<tasks::TorqueLimits>();
  torque_limits_->set_active(p_.torque_limits);
  com_task_ = std::make_unique<tasks::CenterOfMass>(p_.kp_com);
  waist_task_ = std::make_unique<tasks::Waist>(waist_frame_, p_.kp_waist, nv);
  static const char* const swing_names[2] = {"swing_foot_0", "swing_foot_1"};
  static const char* const extreme_names[2][4] = {
      {"foot_0_extreme_0", "foot_0_extreme_1", "foot_0_extreme_2", "foot_0_extreme_3"},
      {"foot_1_extreme_0", "foot_1_extreme_1", "foot_1_extreme_2", "foot_1_extreme_3"}};
  for (std::size_t f = 0; f < 2; ++f) {
    swing_tasks_[f] = std::make_unique<tasks::SwingFoot>(swing_names[f], foot_frames_[f], p_.kp_foot_orientation,
                                                         p_.descent_velocity, nv);
    for (std::size_t i = 0; i < 4; ++i)
      extreme_tasks_[f][i] = std::make_unique<tasks::FootExtreme>(
          extreme_names[f][i], foot_frames_[f], sole_corner(static_cast<int>(f), static_cast<int>(i)), p_.kp_extreme,
          p_.extreme_depth, p_.descent_velocity, nv);
  }
  posture_task_ = std::make_unique<tasks::Posture>(p_.kv_posture);

  // The paper's hierarchy: dynamics (7) < unilateral forces (3) and limits < CoM < waist <
  // swing foot (24) < foot extremes (IV-D) < posture.
  formulation_.add_level("dynamics");
  formulation_.add_task("dynamics", *dynamics_task_);
  formulation_.add_level("contact_and_limits");
  formulation_.add_task("contact_and_limits", *contact_forces_);
  formulation_.add_task("contact_and_limits", *torque_limits_);
  formulation_.add_level("com");
  formulation_.add_task("com", *com_task_);
  formulation_.add_level("waist");
  formulation_.add_task("waist", *waist_task_);
  formulation_.add_level("swing_foot");
  for (auto& task : swing_tasks_) formulation_.add_task("swing_foot", *task);
  formulation_.add_level("foot_extremes");
  for (auto& foot : extreme_tasks_)
    for (auto& task : foot) formulation_.add_task("foot_extremes", *task);
  formulation_.add_level("posture");
  formulation_.add_task("posture", *posture_task_);

  walking_tasks_.contact_forces = contact_forces_.get();
  for (std::size_t f = 0; f < 2; ++f) {
    walking_tasks_.swing[f] = swing_tasks_[f].get();
    for (std::size_t i = 0; i < 4; ++i) walking_tasks_.extremes[f][i] = extreme_tasks_[f][i].get();
  }
}

const model::SE3& WalkingStack::foot_placement(int f) const {
  return model::frame_placement(data_, foot_frames_[static_cast<std::size_t>(f)]);
}

int WalkingStack::contact_points() const {
  return supervisor_.foot(0).solver_points() + supervisor_.foot(1).solver_points();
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
  supervisor_.update(time, target, contacts, {foot_placement(0).translation, foot_placement(1).translation});
  build(time, target);
}

void WalkingStack::set_com_reference(const WalkingTarget* target) {
  Eigen::Vector3d ref_v = Eigen::Vector3d::Zero(), ref_a = Eigen::Vector3d::Zero();
  if (target) {
    com_reference_ = target->com;
    ref_v = target->com_velocity;
    ref_a = target->com_acceleration;
    if (!ever_walked_) generator_com_z0_ = target->com.z();
    ever_walked_ = true;
  } else if (ever_walked_ && foot(0).mode == FootMode::support && foot(1).mode == FootMode::support) {
    const Eigen::Vector3d mid = 0.5 * (foot_placement(0).translation + foot_placement(1).translation);
    com_reference_.head<2>() = mid.head<2>();
  }
  com_task_->set_reference(com_reference_, ref_v, ref_a);
}

void WalkingStack::build(double time, const WalkingTarget* target) {
  const int nv = model_.nv(), nj = model_.nj();
  const Eigen::MatrixXd& A = model::crba(model_, data_, q_);
  b_ = model::nonlinear_effects(model_, data_, q_, v_);
  b_.tail(nj) += damping_.cwiseProduct(v_.tail(nj));

  // Contact bodies: one per foot (a foot without points brings no rows), their Jacobians and
  // (damped) drifts.
  for (int f = 0; f < 2; ++f) {
    const auto& foot = supervisor_.foot(f);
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
  dynamics_.compute(A, b_, bodies_);
  maps_.compute(dynamics_);
  const int nu = dynamics_.motion_dimension(), nf = dynamics_.contact_dimension();

  supervisor_.retarget(walking_tasks_, time, target);
  set_com_reference(target);
  // The waist follows the generator's CoM height, which follows the ground under the feet.
  if (target)
    waist_task_->set_height(waist_height_ + (com_reference_.z() - generator_com_z0_), target->com_velocity.z(),
                            target->com_acceleration.z());
  else
    waist_task_->set_height(waist_height_ + (ever_walked_ ? com_reference_.z() - generator_com_z0_ : 0.0));
  posture_task_->set_reference(posture_reference_);
  const TaskContext context{time, model_, data_, q_, v_, dynamics_, maps_, nu, nf};
  formulation_.build(context, problem_);

  // Output maps: eq. (8) torques, eq. (10) accelerations of the actuated joints.
  T_.resize(nj, nu + nf);
  T_ << maps_.torque_u, maps_.torque_f;
  Q_.setZero(nj, nu + nf);
  Q_.leftCols(nu) = maps_.acceleration_u.bottomRows(nj);
  qdd0_ = maps_.qdd0.tail(nj);
}

}  // namespace foothold::stack
