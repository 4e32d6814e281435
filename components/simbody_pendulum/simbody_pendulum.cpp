// simbody_pendulum: an n-link planar pendulum simulated by Simbody, torque controlled.
//
// The smallest real plant of foothold (until the humanoid plant exists): full Simbody
// dynamics, integrated with error control from one tick to the next.
//
// Ports:   joint_command (in, JointCommand, delay 1: the command of the previous tick)
//          robot_state   (out, RobotState; base fixed at the world origin)
// At tick k the plant applies the latest valid command, integrates from t(k-1) to t(k) and
// publishes the state of t(k); at tick 0 it publishes the initial state. A command with NaN
// or Inf values, or of the wrong size, is not applied: the last valid one is held, and the
// event is counted and reported.
//
// Frames: links hang along -y (Simbody's convention, gravity along -y), joints turn about z;
// q = 0 is hanging straight down.
#include <Simbody.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <memory>
#include <stdexcept>

#include "foothold/plugin.hpp"

namespace foothold::components {
namespace {

/// Applies the held joint torques; reads them from the plant at every force evaluation.
class HeldTorques final : public SimTK::Force::Custom::Implementation {
 public:
  HeldTorques(const SimTK::SimbodyMatterSubsystem& matter, const std::vector<double>& torque)
      : matter_(matter), torque_(torque) {}
  void calcForce(const SimTK::State& state, SimTK::Vector_<SimTK::SpatialVec>&,
                 SimTK::Vector_<SimTK::Vec3>&, SimTK::Vector& mobility_forces) const override {
    for (std::size_t i = 0; i < torque_.size(); ++i)
      matter_.getMobilizedBody(SimTK::MobilizedBodyIndex(static_cast<int>(i) + 1))
          .applyOneMobilityForce(state, 0, torque_[i], mobility_forces);
  }
  SimTK::Real calcPotentialEnergy(const SimTK::State&) const override { return 0; }

 private:
  const SimTK::SimbodyMatterSubsystem& matter_;
  const std::vector<double>& torque_;
};

}  // namespace

class SimbodyPendulum final : public Component {
 public:
  void declare(Declarations& d) override {
    d.input(command_, "joint_command", {1, true});
    d.output(state_, "robot_state");
    d.parameter("links", links_, 2, "number of links (and joints)", {1, 32});
    d.parameter("link_length", length_, 0.5, "length of each link, m", {1e-3, 10.0});
    d.parameter("link_mass", mass_, 1.0, "mass of each link (a uniform rod), kg", {1e-3, 1e3});
    d.parameter("damping", damping_, 0.0, "viscous joint damping, N m s/rad", {0.0, 1e3});
    d.parameter("gravity", gravity_, 9.81, "gravity, m/s^2", {0.0, 100.0});
    d.parameter("initial_position", initial_, {}, "initial joint angles, rad (empty: zeros)",
                {-10.0, 10.0});
    d.parameter("effort_limit", effort_limit_, 100.0, "|tau| bound, N m", {0.0, 1e5});
    d.parameter("accuracy", accuracy_, 1e-8, "integrator relative accuracy", {1e-14, 1e-1});
  }

  void configure(const ConfigureContext& context) override {
    const auto n = static_cast<std::size_t>(links_);
    if (!initial_.empty() && initial_.size() != n)
      throw std::invalid_argument("parameter 'initial_position' has " +
                                  std::to_string(initial_.size()) + " values; expected " +
                                  std::to_string(n));
    period_ = context.period();
    torque_.assign(n, 0.0);
    system_ = std::make_unique<SimTK::MultibodySystem>();
    matter_ = std::make_unique<SimTK::SimbodyMatterSubsystem>(*system_);
    forces_ = std::make_unique<SimTK::GeneralForceSubsystem>(*system_);
    SimTK::Force::Gravity(*forces_, *matter_, -SimTK::YAxis, gravity_);
    const SimTK::Vec3 com(0, -length_ / 2, 0);
    const SimTK::Body::Rigid body(SimTK::MassProperties(
        mass_, com, SimTK::UnitInertia::cylinderAlongY(1e-3, length_ / 2).shiftFromCentroid(com)));
    SimTK::MobilizedBody parent = matter_->Ground();
    for (std::size_t i = 0; i < n; ++i) {
      const SimTK::Vec3 joint = i == 0 ? SimTK::Vec3(0) : SimTK::Vec3(0, -length_, 0);
      SimTK::MobilizedBody::Pin link(parent, SimTK::Transform(joint), body, SimTK::Transform());
      if (damping_ > 0) SimTK::Force::MobilityLinearDamper(*forces_, link, 0, damping_);
      parent = link;
    }
    SimTK::Force::Custom(*forces_, new HeldTorques(*matter_, torque_));
    system_->realizeTopology();
    SimTK::State state = system_->getDefaultState();
    for (std::size_t i = 0; i < n; ++i)
      state.updQ()[static_cast<int>(i)] = initial_.empty() ? 0.0 : initial_[i];
    integrator_ = std::make_unique<SimTK::RungeKuttaMersonIntegrator>(*system_);
    integrator_->setAccuracy(accuracy_);
    integrator_->setAllowInterpolation(false);   // land exactly on every tick
    integrator_->setProjectEveryStep(false);
    integrator_->initialize(state);
    rejected_commands_ = 0;
  }

  void activate() override {
    state_.preallocate([](msg::RobotState& s) {
      s.joint_position().reserve(msg::MAX_JOINTS);
      s.joint_velocity().reserve(msg::MAX_JOINTS);
      s.joint_effort().reserve(msg::MAX_JOINTS);
    });
  }

  UpdateStatus update(const Tick& tick) noexcept override {
    UpdateStatus status = UpdateStatus::ok;
    if (tick.index > 0) {
      status = apply_command();
      try {
        // stepTo returns at every noteworthy point (start, reinitialisation, step limit):
        // go on until the tick's time is reached exactly.
        int calls = 0;
        while (integrator_->getTime() < tick.time && ++calls < 10000)
          integrator_->stepTo(tick.time);
      } catch (const std::exception& error) {
        report("Simbody failed to integrate to t = %.6f s: %s", tick.time, error.what());
        return UpdateStatus::error;
      }
    }
    publish_state();
    return status;
  }

  bool save_state(SavedState& out) const override {
    // q, u and the held torque: enough for another pendulum plant to continue.
    const SimTK::State& s = integrator_->getState();
    out.clear();
    auto put = [&out](double v) {
      const auto* bytes = reinterpret_cast<const std::uint8_t*>(&v);
      out.insert(out.end(), bytes, bytes + sizeof v);
    };
    put(static_cast<double>(links_));
    put(s.getTime());
    for (int i = 0; i < s.getNQ(); ++i) put(s.getQ()[i]);
    for (int i = 0; i < s.getNU(); ++i) put(s.getU()[i]);
    for (double t : torque_) put(t);
    return true;
  }

  bool restore_state(const SavedState& in) override {
    const std::size_t n = static_cast<std::size_t>(links_);
    if (in.size() != (2 + 3 * n) * sizeof(double)) return false;
    auto get = [&in](std::size_t i) {
      double v;
      std::memcpy(&v, in.data() + i * sizeof v, sizeof v);
      return v;
    };
    if (get(0) != static_cast<double>(links_)) return false;
    // Continue from the handed-over state in place: the integrator restarts from it.
    SimTK::State& state = integrator_->updAdvancedState();
    state.setTime(get(1));
    for (std::size_t i = 0; i < n; ++i) {
      state.updQ()[static_cast<int>(i)] = get(2 + i);
      state.updU()[static_cast<int>(i)] = get(2 + n + i);
      torque_[i] = get(2 + 2 * n + i);
    }
    integrator_->reinitialize(SimTK::Stage::Time, false);
    return true;
  }

 private:
  UpdateStatus apply_command() noexcept {
    const msg::JointCommand* command = command_.get();
    if (!command || !command_.fresh()) return UpdateStatus::ok;   // hold the last torque
    const auto& effort = command->effort();
    bool valid = effort.size() == torque_.size();
    for (std::size_t i = 0; valid && i < effort.size(); ++i) valid = std::isfinite(effort[i]);
    if (!valid) {
      ++rejected_commands_;
      report("joint command of tick %llu rejected (%s): holding the last valid one; %llu "
             "rejected so far",
             static_cast<unsigned long long>(command_.sample_tick()),
             effort.size() == torque_.size() ? "NaN or Inf value" : "wrong size",
             static_cast<unsigned long long>(rejected_commands_));
      return UpdateStatus::warning;
    }
    for (std::size_t i = 0; i < effort.size(); ++i)
      torque_[i] = std::clamp(effort[i], -effort_limit_, effort_limit_);
    // The torques changed between steps: the integrator must not reuse derivatives that
    // were computed with the previous ones.
    integrator_->reinitialize(SimTK::Stage::Dynamics, false);
    return UpdateStatus::ok;
  }

  void publish_state() noexcept {
    const SimTK::State& s = integrator_->getState();
    msg::RobotState& out = state_.sample();
    out.base_pose().position() = {0, 0, 0};
    out.base_pose().orientation() = {1, 0, 0, 0};
    out.base_linear_velocity() = {0, 0, 0};
    out.base_angular_velocity() = {0, 0, 0};
    const auto n = torque_.size();
    out.joint_position().resize(n);
    out.joint_velocity().resize(n);
    out.joint_effort().resize(n);
    for (std::size_t i = 0; i < n; ++i) {
      out.joint_position()[i] = s.getQ()[static_cast<int>(i)];
      out.joint_velocity()[i] = s.getU()[static_cast<int>(i)];
      out.joint_effort()[i] = torque_[i];
    }
    out.contact_wrenches().clear();
    state_.publish();
  }

  InputPort<msg::JointCommand> command_;
  OutputPort<msg::RobotState> state_;
  std::int64_t links_ = 2;
  double length_ = 0, mass_ = 0, damping_ = 0, gravity_ = 0, effort_limit_ = 0, accuracy_ = 0;
  double period_ = 0;
  std::vector<double> initial_;
  std::vector<double> torque_;
  std::uint64_t rejected_commands_ = 0;
  std::unique_ptr<SimTK::MultibodySystem> system_;
  std::unique_ptr<SimTK::SimbodyMatterSubsystem> matter_;
  std::unique_ptr<SimTK::GeneralForceSubsystem> forces_;
  std::unique_ptr<SimTK::Integrator> integrator_;
};

}  // namespace foothold::components

FOOTHOLD_PLUGIN(foothold::components::SimbodyPendulum, "simbody_pendulum",
                "n-link pendulum in Simbody: joint_command (effort) -> robot_state")
