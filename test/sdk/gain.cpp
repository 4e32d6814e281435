// The README's "Writing a component" example, built out of tree: scales a joint command.
#include <algorithm>

#include "foothold/plugin.hpp"

class Gain final : public foothold::Component {
 public:
  void declare(foothold::Declarations& d) override {
    d.input(in_, "joint_command_raw");
    d.output(out_, "joint_command");
    d.parameter("gain", gain_, 1.0, "scale of every joint effort", {0.0, 10.0});
  }
  void activate() override {
    out_.preallocate([](foothold::msg::JointCommand& c) {
      c.effort().reserve(foothold::msg::MAX_JOINTS);
      c.position().reserve(foothold::msg::MAX_JOINTS);
      c.velocity().reserve(foothold::msg::MAX_JOINTS);
      c.acceleration().reserve(foothold::msg::MAX_JOINTS);
    });
  }
  foothold::UpdateStatus update(const foothold::Tick&) noexcept override {
    const auto* in = in_.get();   // null until something is published
    if (!in) return foothold::UpdateStatus::ok;
    auto& out = out_.sample();    // a preallocated buffer: fill it all
    out.mode(in->mode());
    out.effort().assign(in->effort().begin(), in->effort().end());
    for (double& effort : out.effort()) effort *= gain_;
    out.position().assign(in->position().begin(), in->position().end());
    out.velocity().assign(in->velocity().begin(), in->velocity().end());
    out.acceleration().assign(in->acceleration().begin(), in->acceleration().end());
    out_.publish();               // stamped with the tick and the simulated time
    return foothold::UpdateStatus::ok;
  }

 private:
  foothold::InputPort<foothold::msg::JointCommand> in_;
  foothold::OutputPort<foothold::msg::JointCommand> out_;
  double gain_ = 1.0;
};

FOOTHOLD_PLUGIN(Gain, "gain", "scales a joint command")
