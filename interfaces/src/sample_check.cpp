#include "foothold/runtime/sample_check.hpp"

#include <cmath>

namespace foothold::runtime {
namespace {

// A tolerance on unit lengths that any double-precision writer meets after normalising,
// and that a garbage or zero vector does not.
constexpr double kUnitTolerance = 1e-3;

template <class Values>
bool finite(const Values& values) {
  for (double v : values)
    if (!std::isfinite(v)) return false;
  return true;
}

template <class Values>
bool unit(const Values& values) {
  double squared = 0.0;
  for (double v : values) squared += v * v;
  return std::abs(std::sqrt(squared) - 1.0) < kUnitTolerance;
}

// Each check names the first field that fails; `why` stays null while everything passes.
struct Check {
  const char* why = nullptr;
  void require(bool ok, const char* reason) {
    if (!why && !ok) why = reason;
  }
};

void check_pose(Check& c, const msg::Pose& pose, const char* non_finite, const char* not_unit) {
  c.require(finite(pose.position()) && finite(pose.orientation()), non_finite);
  c.require(unit(pose.orientation()), not_unit);
}

template <class Enum>
bool in_range(Enum value, Enum last) {
  return static_cast<unsigned>(value) <= static_cast<unsigned>(last);
}

}  // namespace

const char* check_sample(const msg::RobotState& s) {
  Check c;
  c.require(std::isfinite(s.sim_time()), "non-finite sim_time");
  check_pose(c, s.base_pose(), "non-finite base_pose", "base_pose orientation is not a unit quaternion");
  c.require(finite(s.base_linear_velocity()) && finite(s.base_angular_velocity()),
            "non-finite base velocity");
  c.require(s.joint_velocity().size() == s.joint_position().size() &&
                s.joint_effort().size() == s.joint_position().size(),
            "joint_position, joint_velocity and joint_effort differ in size");
  c.require(finite(s.joint_position()), "non-finite joint_position");
  c.require(finite(s.joint_velocity()), "non-finite joint_velocity");
  c.require(finite(s.joint_effort()), "non-finite joint_effort");
  for (const auto& w : s.contact_wrenches())
    c.require(finite(w.measured().force()) && finite(w.measured().moment()),
              "non-finite contact_wrenches");
  return c.why;
}

const char* check_sample(const msg::JointCommand& s) {
  Check c;
  c.require(std::isfinite(s.sim_time()), "non-finite sim_time");
  c.require(in_range(s.mode(), msg::COMMAND_POSITION), "mode out of range");
  c.require(finite(s.effort()), "non-finite effort");
  c.require(finite(s.position()), "non-finite position");
  c.require(finite(s.velocity()), "non-finite velocity");
  c.require(finite(s.acceleration()), "non-finite acceleration");
  c.require(s.velocity().empty() || s.velocity().size() == s.position().size(),
            "velocity and position differ in size");
  return c.why;
}

const char* check_sample(const msg::ContactSet& s) {
  Check c;
  c.require(std::isfinite(s.sim_time()), "non-finite sim_time");
  for (const auto& p : s.points()) {
    c.require(finite(p.position_local()) && finite(p.position_world()) && finite(p.normal_world()) &&
                  std::isfinite(p.distance()),
              "non-finite contact point");
    c.require(unit(p.normal_world()), "contact normal_world is not a unit vector");
  }
  return c.why;
}

const char* check_sample(const msg::WalkingCommand& s) {
  Check c;
  c.require(std::isfinite(s.sim_time()), "non-finite sim_time");
  c.require(std::isfinite(s.forward_velocity()) && std::isfinite(s.lateral_velocity()) &&
                std::isfinite(s.yaw_rate()),
            "non-finite velocity");
  return c.why;
}

const char* check_sample(const msg::WalkingReference& s) {
  Check c;
  c.require(std::isfinite(s.sim_time()), "non-finite sim_time");
  c.require(finite(s.com_position()) && finite(s.com_velocity()) && finite(s.com_acceleration()) &&
                finite(s.zmp()),
            "non-finite CoM or ZMP");
  c.require(in_range(s.phase(), msg::SUPPORT_LEFT), "phase out of range");
  // +infinity is the documented "standing" value.
  c.require(!std::isnan(s.phase_time_left()), "phase_time_left is NaN");
  check_pose(c, s.left_foot(), "non-finite left_foot", "left_foot orientation is not a unit quaternion");
  check_pose(c, s.right_foot(), "non-finite right_foot", "right_foot orientation is not a unit quaternion");
  for (const auto& step : s.next_steps()) {
    c.require(in_range(step.foot(), msg::FOOT_LEFT), "next_steps foot out of range");
    check_pose(c, step.sole_pose(), "non-finite next_steps pose",
               "next_steps orientation is not a unit quaternion");
    c.require(std::isfinite(step.landing_time()), "non-finite next_steps landing_time");
  }
  return c.why;
}

const char* check_sample(const msg::WalkingStatus& s) {
  Check c;
  c.require(std::isfinite(s.sim_time()), "non-finite sim_time");
  c.require(finite(s.com_measured()) && finite(s.com_reference()) &&
                finite(s.com_velocity_measured()), "non-finite CoM");
  for (const msg::FootStatus* f : {&s.left(), &s.right()}) {
    c.require(in_range(f->mode(), msg::FOOT_LANDING), "foot mode out of range");
    c.require(in_range(f->first_case(), msg::LANDING_PATCH), "foot first_case out of range");
    c.require(finite(f->measured().position()) && finite(f->measured().orientation()) &&
                  finite(f->reference().position()) && finite(f->reference().orientation()) &&
                  finite(f->target()),
              "non-finite foot pose");
  }
  return c.why;
}

const char* check_sample(const msg::HqpProblem& s) {
  Check c;
  c.require(std::isfinite(s.sim_time()), "non-finite sim_time");
  const std::size_t rows = s.lower().size();
  c.require(s.num_variables() <= msg::MAX_HQP_VARIABLES, "num_variables beyond MAX_HQP_VARIABLES");
  c.require(s.a().size() == rows * s.num_variables(), "a is not rows x num_variables");
  c.require(s.upper().size() == rows && s.equality().size() == rows,
            "lower, upper and equality differ in size");
  for (const auto& level : s.levels())
    c.require(static_cast<std::size_t>(level.first_row()) + level.row_count() <= rows &&
                  std::isfinite(level.damping()) && level.damping() >= 0.0,
              "a level's rows are outside the problem, or its damping is not >= 0");
  c.require(finite(s.a()), "non-finite a");
  // Bounds may be infinite (one-sided rows), never NaN.
  for (std::size_t i = 0; i < rows && !c.why; ++i)
    c.require(!std::isnan(s.lower()[i]) && !std::isnan(s.upper()[i]), "NaN bound");
  c.require(in_range(s.output_kind(), msg::OUTPUT_JOINT_ACCELERATION), "output_kind out of range");
  c.require(s.output_size() <= msg::MAX_HQP_OUTPUTS && s.output2_size() <= msg::MAX_HQP_OUTPUTS,
            "output size beyond MAX_HQP_OUTPUTS");
  c.require(s.y0().size() == s.output_size() &&
                s.y_matrix().size() == s.output_size() * s.num_variables() &&
                s.y0_2().size() == s.output2_size() &&
                s.y_matrix_2().size() == s.output2_size() * s.num_variables(),
            "output map sizes disagree with output_size and num_variables");
  c.require(finite(s.y0()) && finite(s.y_matrix()) && finite(s.y0_2()) && finite(s.y_matrix_2()),
            "non-finite output map");
  return c.why;
}

const char* check_sample(const msg::HqpSolution& s) {
  Check c;
  c.require(std::isfinite(s.sim_time()), "non-finite sim_time");
  c.require(in_range(s.status(), msg::HQP_NOT_SOLVED), "status out of range");
  c.require(finite(s.x()), "non-finite x");
  return c.why;
}

const char* check_sample(const msg::ComponentStatus& s) {
  Check c;
  c.require(in_range(s.state(), msg::STATE_FINALIZED), "state out of range");
  return c.why;
}

const char* check_sample(const msg::ExecutorRequest& s) {
  Check c;
  c.require(in_range(s.kind(), msg::REQUEST_START), "kind out of range");
  return c.why;
}

const char* check_sample(const msg::ExecutorReply&) { return nullptr; }

}  // namespace foothold::runtime
