// effort_limiter: the safety layer between a controller and the robot. Clamps each joint
// effort to +-effort_limit and its change per tick to +-rate_limit * period, and replaces a
// command with NaN/Inf values by the last safe one (counted and reported).
//
// Ports:   joint_command_raw (in, JointCommand)  ->  joint_command (out, JointCommand)
#include <algorithm>
#include <cmath>

#include "foothold/plugin.hpp"

namespace foothold::components {

class EffortLimiter final : public Component {
 public:
  void declare(Declarations& d) override {
    d.input(raw_, "joint_command_raw");
    d.output(safe_, "joint_command");
    d.parameter("effort_limit", effort_limit_, 100.0, "|tau| bound, N m", {0.0, 1e6});
    d.parameter("rate_limit", rate_limit_, 1e5, "|d tau / dt| bound, N m/s", {0.0, 1e9});
  }

  void configure(const ConfigureContext& context) override {
    max_step_ = rate_limit_ * context.period();
    last_.clear();
    last_.reserve(msg::MAX_JOINTS);
    rejected_ = 0;
  }

  void activate() override {
    safe_.preallocate([](msg::JointCommand& c) {
      c.effort().reserve(msg::MAX_JOINTS);
      c.position().reserve(msg::MAX_JOINTS);
      c.velocity().reserve(msg::MAX_JOINTS);
      c.acceleration().reserve(msg::MAX_JOINTS);
    });
  }

  UpdateStatus update(const Tick&) noexcept override {
    const msg::JointCommand* raw = raw_.get();
    if (!raw || !raw_.fresh()) return UpdateStatus::ok;
    const auto& effort = raw->effort();
    bool finite = true;
    for (double e : effort) finite = finite && std::isfinite(e);
    if (!finite) {
      ++rejected_;
      report("command of tick %llu has NaN/Inf efforts: replaced by the last safe one (%llu so far)",
             static_cast<unsigned long long>(raw_.sample_tick()),
             static_cast<unsigned long long>(rejected_));
      if (last_.size() != effort.size()) return UpdateStatus::warning;
    }
    if (last_.size() != effort.size()) last_.assign(effort.size(), 0.0);
    msg::JointCommand& out = safe_.sample();
    out.mode(raw->mode());
    out.position().assign(raw->position().begin(), raw->position().end());
    out.velocity().assign(raw->velocity().begin(), raw->velocity().end());
    out.acceleration().assign(raw->acceleration().begin(), raw->acceleration().end());
    out.effort().resize(effort.size());
    for (std::size_t i = 0; i < effort.size(); ++i) {
      const double wanted = finite ? std::clamp(effort[i], -effort_limit_, effort_limit_) : last_[i];
      last_[i] = std::clamp(wanted, last_[i] - max_step_, last_[i] + max_step_);
      out.effort()[i] = last_[i];
    }
    safe_.publish();
    return finite ? UpdateStatus::ok : UpdateStatus::warning;
  }

 private:
  InputPort<msg::JointCommand> raw_;
  OutputPort<msg::JointCommand> safe_;
  double effort_limit_ = 0, rate_limit_ = 0, max_step_ = 0;
  std::vector<double> last_;
  std::uint64_t rejected_ = 0;
};

}  // namespace foothold::components

FOOTHOLD_PLUGIN(foothold::components::EffortLimiter, "effort_limiter",
                "clamps joint efforts and their rate: joint_command_raw -> joint_command")
