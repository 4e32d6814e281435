// Plugins used by the framework tests. Each file is built into its own library; the macro
// FOOTHOLD_TEST_PLUGIN selects which one this translation unit is.
#include <cstdint>
#include <stdexcept>

#include "foothold/plugin.hpp"

namespace foothold::test {

/// Publishes a constant joint effort: a stand-in controller whose output is recognisable
/// (swap tests), declared with the same ports as joint_pd.
class ConstantEffort final : public Component {
 public:
  void declare(Declarations& d) override {
    d.input(state_, "robot_state");
    d.output(command_, "joint_command");
    d.parameter("effort", effort_, 0.25, "effort on every joint, N m");
    d.parameter("joints", joints_, 2, "number of joints", {1, 64});
    d.parameter("fail_configure", fail_configure_, false, "throw from configure (tests)");
  }
  void configure(const ConfigureContext&) override {
    if (fail_configure_) throw std::runtime_error("configured to fail");
  }
  void activate() override {
    command_.preallocate([](msg::JointCommand& c) { c.effort().reserve(msg::MAX_JOINTS); });
  }
  UpdateStatus update(const Tick&) noexcept override {
    msg::JointCommand& c = command_.sample();
    c.mode(msg::COMMAND_EFFORT);
    c.effort().assign(static_cast<std::size_t>(joints_), effort_);
    c.position().clear();
    c.velocity().clear();
    c.acceleration().clear();
    command_.publish();
    return UpdateStatus::ok;
  }

 private:
  InputPort<msg::RobotState> state_;
  OutputPort<msg::JointCommand> command_;
  double effort_ = 0;
  std::int64_t joints_ = 2;
  bool fail_configure_ = false;
};

}  // namespace foothold::test

#if defined(FOOTHOLD_TEST_PLUGIN_CONSTANT_EFFORT)
FOOTHOLD_PLUGIN(foothold::test::ConstantEffort, "test_constant_effort",
                "test: constant joint effort")
#elif defined(FOOTHOLD_TEST_PLUGIN_BAD_ABI)
extern "C" __attribute__((visibility("default")))
const std::uint32_t foothold_plugin_abi_version = 999;
#elif defined(FOOTHOLD_TEST_PLUGIN_NO_SYMBOL)
extern "C" __attribute__((visibility("default"))) int not_a_plugin() { return 0; }
#endif
