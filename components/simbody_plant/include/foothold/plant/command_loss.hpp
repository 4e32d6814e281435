// What the plant applies when its controller goes quiet (killed, stopped, disconnected, or
// sending only invalid commands), and before the first command arrives: a safe command,
// never nothing, as ros2_control and OROCOS promise of their hardware interfaces.
//   hold  the torques applied when the commands stopped, as feed-forward, plus a joint PD
//         to the posture of that instant (before any command: no feed-forward, the posture
//         of that tick);
//   damp  a joint damper, tau = -kd qd;
//   zero  no torque (the joints' own damping remains).
// Gains follow each joint's inertia I (plant_core.hpp: joint_inertias) so that one
// bandwidth suits a hip and a wrist alike: kp = I w^2, kd = 2 zeta I w, w = 2 pi bandwidth.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace foothold::plant {

enum class SafeCommand { hold, damp, zero };

/// "hold", "damp", "zero"; throws std::invalid_argument otherwise.
SafeCommand parse_safe_command(const std::string& name);
const char* to_string(SafeCommand kind);

struct CommandLossOptions {
  SafeCommand kind = SafeCommand::hold;
  double timeout = 0.0025;       ///< s without a valid command before the safe one applies
  double bandwidth = 20.0;       ///< Hz, of each joint's safe PD (or damper)
  double damping_ratio = 1.0;
};

/// Tick by tick: is the controller's command still current, and if not, the safe torques.
/// Allocates in configure() only.
class CommandWatchdog {
 public:
  void configure(const CommandLossOptions& options, const std::vector<double>& joint_inertias);

  /// A valid command was applied at simulated time `time`. True when it ends a loss.
  bool command_applied(double time);
  /// No valid command at `time`: true when the safe command must apply now.
  bool due(double time) const {
    return !have_command_ || time - last_command_time_ > options_.timeout + 1e-12;
  }
  /// Starts a loss at `time` from the joint positions and the torques applied until now.
  void engage(double time, const double* position, const double* applied);
  /// The safe torques for the current joint state (valid once engaged).
  void safe_torques(const double* position, const double* velocity, double* torque) const;

  bool engaged() const { return engaged_; }
  bool ever_commanded() const { return have_command_; }
  std::uint64_t losses() const { return losses_; }   ///< loss episodes after a first command
  double last_command_time() const { return last_command_time_; }
  double engaged_since() const { return engaged_since_; }
  const CommandLossOptions& options() const { return options_; }

  /// What a replacement needs to go on (a runtime swap); see PlantCore::save_state.
  template <class Archive>
  void save_state(Archive& a) const { state_fields(*this, a); }
  template <class Archive>
  void restore_state(Archive& a) { state_fields(*this, a); }

 private:
  template <class Self, class Archive>
  static void state_fields(Self& w, Archive& a) {
    a.vector(w.hold_position_);
    a.vector(w.feedforward_);
    a.value(w.have_command_);
    a.value(w.engaged_);
    a.value(w.last_command_time_);
    a.value(w.engaged_since_);
    a.value(w.losses_);
  }

  CommandLossOptions options_;
  std::vector<double> kp_, kd_, hold_position_, feedforward_;
  bool have_command_ = false, engaged_ = false;
  double last_command_time_ = 0.0, engaged_since_ = 0.0;
  std::uint64_t losses_ = 0;
};

}  // namespace foothold::plant
