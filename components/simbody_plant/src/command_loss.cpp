#include "foothold/plant/command_loss.hpp"

#include <cmath>
#include <stdexcept>

namespace foothold::plant {

SafeCommand parse_safe_command(const std::string& name) {
  if (name == "hold") return SafeCommand::hold;
  if (name == "damp") return SafeCommand::damp;
  if (name == "zero") return SafeCommand::zero;
  throw std::invalid_argument("safe command '" + name + "': expected hold, damp or zero");
}

const char* to_string(SafeCommand kind) {
  switch (kind) {
    case SafeCommand::hold: return "hold";
    case SafeCommand::damp: return "damp";
    case SafeCommand::zero: return "zero";
  }
  return "?";
}

void CommandWatchdog::configure(const CommandLossOptions& options,
                                const std::vector<double>& joint_inertias) {
  if (!(options.timeout >= 0.0) || !(options.bandwidth > 0.0) || !(options.damping_ratio >= 0.0))
    throw std::invalid_argument("command loss: timeout >= 0, bandwidth > 0, damping ratio >= 0");
  options_ = options;
  const double w = 2.0 * M_PI * options.bandwidth;
  const std::size_t n = joint_inertias.size();
  kp_.resize(n);
  kd_.resize(n);
  for (std::size_t j = 0; j < n; ++j) {
    kp_[j] = joint_inertias[j] * w * w;
    kd_[j] = 2.0 * options.damping_ratio * joint_inertias[j] * w;
  }
  hold_position_.assign(n, 0.0);
  feedforward_.assign(n, 0.0);
  have_command_ = engaged_ = false;
  last_command_time_ = engaged_since_ = 0.0;
  losses_ = 0;
}

bool CommandWatchdog::command_applied(double time) {
  have_command_ = true;
  last_command_time_ = time;
  const bool ended = engaged_;
  engaged_ = false;
  return ended;
}

void CommandWatchdog::engage(double time, const double* position, const double* applied) {
  engaged_ = true;
  engaged_since_ = time;
  if (have_command_) ++losses_;
  for (std::size_t j = 0; j < kp_.size(); ++j) {
    hold_position_[j] = position[j];
    feedforward_[j] = have_command_ ? applied[j] : 0.0;
  }
}

void CommandWatchdog::safe_torques(const double* position, const double* velocity,
                                   double* torque) const {
  for (std::size_t j = 0; j < kp_.size(); ++j) {
    switch (options_.kind) {
      case SafeCommand::hold:
        torque[j] = feedforward_[j] + kp_[j] * (hold_position_[j] - position[j]) - kd_[j] * velocity[j];
        break;
      case SafeCommand::damp: torque[j] = -kd_[j] * velocity[j]; break;
      case SafeCommand::zero: torque[j] = 0.0; break;
    }
  }
}

}  // namespace foothold::plant
