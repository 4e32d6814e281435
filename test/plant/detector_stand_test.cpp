// The contact detector component on the standing robot: the plant (real Simbody physics) and
// the detector (real FCL queries) agree that both soles are down at their 4 corners.
#include <gtest/gtest.h>

#include "foothold/runtime/executor.hpp"

using namespace foothold;
using namespace foothold::runtime;

namespace {
struct ContactLog {
  std::size_t last_count = 0;
  int left = 0, right = 0;
  double max_abs_distance = 0.0;
};
class ContactProbe final : public Component {
 public:
  explicit ContactProbe(ContactLog& log) : log_(log) {}
  void declare(Declarations& d) override { d.input(in_, "detected_contacts"); }
  UpdateStatus update(const Tick&) noexcept override {
    const msg::ContactSet* set = in_.get();
    if (!set || !in_.fresh()) return UpdateStatus::error;
    log_.last_count = set->points().size();
    log_.left = log_.right = 0;
    log_.max_abs_distance = 0.0;
    for (const auto& p : set->points()) {
      (p.body().to_string() == "LLEG_LINK5" ? log_.left : log_.right) += 1;
      log_.max_abs_distance = std::max(log_.max_abs_distance, std::fabs(p.distance()));
    }
    return UpdateStatus::ok;
  }

 private:
  ContactLog& log_;
  InputPort<msg::ContactSet> in_;
};
}  // namespace

TEST(ContactDetectorComponent, BothSolesOfTheStandingRobotTouchAtTheirCorners) {
  Deployment deployment = load_deployment(std::string(FOOTHOLD_SOURCE_DIR) + "/deploy/stand_flat.xml");
  ComponentConfig detector;
  detector.name = "contacts";
  detector.plugin = "fcl_contact_detector";
  detector.parameters["robot"] = {"sim/robots/hrp2/robot.xml", 0};
  detector.process = deployment.processes.back().name;
  deployment.processes.back().components.push_back(detector);
  ComponentConfig probe = detector;
  probe.name = "probe";
  probe.plugin = "contact_probe";
  probe.parameters.clear();
  deployment.processes.back().components.push_back(probe);
  ContactLog log;
  ExecutorOptions options;
  options.use_dds = false;
  options.verbose = false;
  options.max_ticks = 1000;
  options.builtin_plugins["contact_probe"] = [&log] { return std::make_unique<ContactProbe>(log); };
  Executor executor(deployment, options);
  executor.setup();
  const RunResult result = executor.run();
  ASSERT_FALSE(result.failed) << result.failure;
  EXPECT_EQ(log.last_count, 8u);
  EXPECT_EQ(log.left, 4);
  EXPECT_EQ(log.right, 4);
  // The penalty contact lets the soles sink a little under the robot's weight.
  EXPECT_LT(log.max_abs_distance, 0.002);
}
