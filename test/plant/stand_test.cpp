// The plant plugin with the real joint_pd plugin through foothold's Executor (no DDS):
// dropped from 5 cm onto flat ground, the robot comes to rest, its feet do not slide, the
// measured contact wrenches balance its weight, and update() does not allocate. Also: a NaN
// command is not applied.
#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <map>
#include <new>
#include <sstream>

#include "foothold/model/robot_description.hpp"
#include "foothold/model/robot_model.hpp"
#include "foothold/plant/plant_core.hpp"
#include "foothold/runtime/executor.hpp"
#include "foothold/runtime/mcap.hpp"
#include "test_support.hpp"

using namespace foothold;
using namespace foothold::runtime;

#include "../support/allocation_counter.hpp"

using foothold::test::allocations;
using foothold::test::count_allocations;

namespace {

std::string read_text(const std::string& path) {
  std::ifstream in(path);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

void replace(std::string& text, const std::string& from, const std::string& to) {
  const auto at = text.find(from);
  ASSERT_NE(at, std::string::npos) << from;
  text.replace(at, from.size(), to);
}

/// What the probe saw at one tick.
struct Snapshot {
  double time = 0;
  double base_z = 0;
  double max_speed = 0;                         // largest |joint velocity| and base speed
  Eigen::Vector3d total_force = Eigen::Vector3d::Zero();
  bool both_feet_in_contact = false;
  std::map<std::string, Eigen::Vector3d> sole_points;   // "link x y" -> world position
  std::vector<double> effort;
};

/// Watches robot_state and contacts; keeps the snapshots of the ticks asked for.
class Probe final : public Component {
 public:
  Probe(std::map<std::uint64_t, Snapshot>* store) : store_(store) {}
  void declare(Declarations& d) override {
    d.input(state_, "robot_state");
    d.input(contacts_, "contacts");
  }
  UpdateStatus update(const Tick& tick) noexcept override {
    auto it = store_->find(tick.index);
    if (it == store_->end()) return UpdateStatus::ok;
    Snapshot& s = it->second;
    const msg::RobotState* state = state_.get();
    const msg::ContactSet* contacts = contacts_.get();
    if (!state || !contacts) return UpdateStatus::ok;
    s.time = tick.time;
    s.base_z = state->base_pose().position()[2];
    s.max_speed = std::hypot(state->base_linear_velocity()[0], state->base_linear_velocity()[1],
                             state->base_linear_velocity()[2]);
    for (double v : state->joint_velocity()) s.max_speed = std::max(s.max_speed, std::abs(v));
    s.both_feet_in_contact = state->contact_wrenches().size() == 2;
    for (const auto& w : state->contact_wrenches()) {
      s.total_force += Eigen::Vector3d(w.measured().force()[0], w.measured().force()[1], w.measured().force()[2]);
      s.both_feet_in_contact = s.both_feet_in_contact && w.in_contact();
    }
    for (const auto& c : contacts->points()) {
      if (c.distance() >= 0) continue;
      char key[96];
      std::snprintf(key, sizeof key, "%s %.3f %.3f", c.body().c_str(), c.position_local()[0], c.position_local()[1]);
      s.sole_points[key] = {c.position_world()[0], c.position_world()[1], c.position_world()[2]};
    }
    s.effort.assign(state->joint_effort().begin(), state->joint_effort().end());
    return UpdateStatus::ok;
  }

 private:
  std::map<std::uint64_t, Snapshot>* store_;
  InputPort<msg::RobotState> state_;
  InputPort<msg::ContactSet> contacts_;
};

ExecutorOptions local_options() {
  ExecutorOptions options;
  options.use_dds = false;
  options.verbose = false;
  options.plugin_dirs = {FOOTHOLD_PLUGIN_DIR};
  return options;
}

}  // namespace

TEST(PlantStand, StandFlatDeploymentHoldsTheHalfSittingPostureFile) {
  const Deployment deployment = load_deployment(test::source("deploy/stand_flat.xml"));
  const ComponentConfig* controller = deployment.find_component("controller");
  ASSERT_NE(controller, nullptr);
  ASSERT_EQ(controller->parameters.count("posture"), 1u);
  std::istringstream in(controller->parameters.at("posture").value);
  std::vector<double> posture;
  for (double v; in >> v;) posture.push_back(v);
  const auto model = foothold::model::RobotModel::from_urdf_file(test::hrp2_urdf());
  ASSERT_EQ(posture.size(), static_cast<std::size_t>(model.nj()));
  for (const auto& [joint, angle] : model::read_posture(test::source("sim/robots/hrp2/half_sitting.txt")))
    EXPECT_DOUBLE_EQ(posture[static_cast<std::size_t>(model.joint_index(joint))], angle) << joint;
}

TEST(PlantStand, DroppedFromFiveCentimetresItRestsWithoutSlidingAndBalancesItsWeight) {
  std::string xml = read_text(test::source("deploy/stand_flat.xml"));
  replace(xml, "duration=\"10\"", "duration=\"6\"");
  replace(xml, "<param name=\"fall_height\" value=\"0.45\"/>",
          "<param name=\"fall_height\" value=\"0.45\"/><param name=\"drop_height\" value=\"0.05\"/>");
  replace(xml, "</process>", "<component name=\"probe\" plugin=\"probe\"/></process>");
  std::map<std::uint64_t, Snapshot> snapshots{{1000, {}}, {5999, {}}};
  ExecutorOptions options = local_options();
  options.builtin_plugins["probe"] = [&snapshots] { return std::make_unique<Probe>(&snapshots); };
  // Count the heap allocations of the plant's update() (after its first second).
  options.update_observer = [](const std::string& component, bool before) {
    static long ticks = 0;
    if (component != "plant") return;
    if (before && ++ticks > 1000) count_allocations = true;
    if (!before) count_allocations = false;
  };
  allocations = 0;
  Executor executor(parse_deployment(xml, "stand_flat.xml", test::source("deploy")), options);
  executor.setup();
  const RunResult result = executor.run();
  ASSERT_FALSE(result.failed) << result.failure;
  ASSERT_EQ(result.stopped_by, "duration") << result.verdict;
  const Snapshot& settled = snapshots[1000];
  const Snapshot& last = snapshots[5999];

  // At rest, standing (waist near its half-sitting height) on both feet.
  std::printf("base height %.4f m at 1 s, %.4f m at 6 s; max speed at 6 s %.2g\n", settled.base_z,
              last.base_z, last.max_speed);
  EXPECT_NEAR(last.base_z, 0.7487, 0.02);
  EXPECT_LT(last.max_speed, 1e-3);
  EXPECT_TRUE(last.both_feet_in_contact);

  // Feet slide less than 1 mm over the 5 s after the landing.
  ASSERT_FALSE(settled.sole_points.empty());
  double slip = 0;
  int matched = 0;
  for (const auto& [key, p] : settled.sole_points) {
    const auto it = last.sole_points.find(key);
    if (it == last.sole_points.end()) continue;
    ++matched;
    slip = std::max(slip, std::hypot(it->second.x() - p.x(), it->second.y() - p.y()));
  }
  std::printf("sole slip over 5 s: %.3g m (%d points)\n", slip, matched);
  EXPECT_GE(matched, 8);
  EXPECT_LT(slip, 1e-3);

  // The measured contact wrenches carry the weight (within 1 %) and no net horizontal force.
  const double weight = 58.1 * 9.81;
  std::printf("contact force %.2f %.2f %.2f N, weight %.2f N (%.3f %%)\n", last.total_force.x(),
              last.total_force.y(), last.total_force.z(), weight,
              100 * (last.total_force.z() - weight) / weight);
  EXPECT_NEAR(last.total_force.z(), weight, 0.01 * weight);
  EXPECT_LT(std::hypot(last.total_force.x(), last.total_force.y()), 0.01 * weight);

  // The plant's own code allocates nothing in update(); Simbody's realize(Acceleration)
  // allocates two small temporaries per evaluation (calcTreeForwardDynamicsOperator), i.e.
  // 4 per 1 ms tick at the 0.5 ms step. Anything more is ours.
  std::printf("heap allocations in 5000 plant updates: %ld\n", allocations.load());
  EXPECT_LE(allocations.load(), 4 * 5000);
}

TEST(PlantStand, TheWalkingControllersComponentsDoNotAllocateInUpdateWhileStanding) {
  // walk_flat.xml without its walking script: the generator stands, the detector samples the
  // soles on their grids, the stack builds its full standing problem every tick
  // and HCOD solves it. After the first second (buffers sized, the robot settled), their
  // update() allocates nothing: operator new and malloc (Eigen) are both counted.
  std::string xml = read_text(test::source("deploy/walk_flat.xml"));
  replace(xml, "duration=\"26\"", "duration=\"3\"");
  replace(xml, "<param name=\"schedule\" value=\"1.0 0.1 0 0; 21.0 0.1 0 0.1\"/>",
          "<param name=\"schedule\" value=\"0 0 0 0\"/>");
  replace(xml, "<param name=\"output\" value=\"build/walk_flat\"/>", "<param name=\"output\" value=\"\"/>");
  std::map<std::string, long> per_component;
  long counted_ticks = 0, ticks = 0;
  ExecutorOptions options = local_options();
  options.update_observer = [&](const std::string& component, bool before) {
    if (component == "plant" && before) ++ticks;
    if (component == "plant") return;   // Simbody's own temporaries: PlantStand above
    if (before) {
      foothold::test::allocations = 0;
      count_allocations = ticks > 1000;
      counted_ticks += component == "stack" && ticks > 1000;
    } else {
      count_allocations = false;
      per_component[component] += foothold::test::allocations.load();
    }
  };
  Executor executor(parse_deployment(xml, "walk_flat.xml", test::source("deploy")), options);
  executor.setup();
  const RunResult result = executor.run();
  ASSERT_FALSE(result.failed) << result.failure;
  ASSERT_EQ(result.stopped_by, "duration") << result.verdict;
  EXPECT_EQ(counted_ticks, 2000);
  for (const char* component : {"script", "pattern_generator", "detector", "stack", "solver", "recorder"}) {
    ASSERT_EQ(per_component.count(component), 1u) << component;
    EXPECT_EQ(per_component[component], 0) << component << " allocated in update() over 2000 ticks";
  }
}

// The same walking controllers standing, recorded (MCAP): the tick thread's whole tick (every update,
// every publish and the recording of every sample) allocates nothing, but for the plant's
// update (Simbody's own temporaries, PlantStand above). Only the tick thread is counted: the
// recorder's writer thread compresses and writes on its own.
TEST(PlantStand, ARecordedWalkingTickAllocatesNothingOutsideThePlantsUpdate) {
  std::string xml = read_text(test::source("deploy/walk_flat.xml"));
  replace(xml, "duration=\"26\"", "duration=\"3\"");
  // Standing, as the test above: once walking, the stack's update() still allocates when the
  // number of contacts changes (DecoupledDynamics::compute resizes), a known gap.
  replace(xml, "<param name=\"schedule\" value=\"1.0 0.1 0 0; 21.0 0.1 0 0.1\"/>",
          "<param name=\"schedule\" value=\"0 0 0 0\"/>");
  replace(xml, "<param name=\"output\" value=\"build/walk_flat\"/>", "<param name=\"output\" value=\"\"/>");
  long ticks = 0, counted = 0;
  ExecutorOptions options = local_options();
  options.record_path = ::testing::TempDir() + "/allocation_walk.mcap";
  options.record_all = true;   // every sample of every topic goes through the recording path
  options.update_observer = [&](const std::string& component, bool before) {
    if (component != "plant") return;
    if (before) {
      // Off for the plant's update; on from its end to the next tick's plant update, which
      // covers every other component and every publish and recording of the tick.
      count_allocations = false;
      counted += foothold::test::allocations.exchange(0);
      ++ticks;
    } else {
      foothold::test::count_only_thread = pthread_self();
      count_allocations = ticks > 1000;
    }
  };
  Executor executor(parse_deployment(xml, "walk_flat.xml", test::source("deploy")), options);
  executor.setup();
  const RunResult result = executor.run();
  count_allocations = false;
  foothold::test::count_only_thread = 0;
  ASSERT_FALSE(result.failed) << result.failure;
  ASSERT_EQ(result.ticks, 3000u);
  EXPECT_EQ(counted, 0) << "allocations on the tick thread over 2000 recorded ticks";
  const foothold::runtime::mcap::Reader reader(options.record_path);
  EXPECT_GE(reader.statistics().message_count, 3000u * 8u);   // every tick of 8+ topics
}

namespace {
/// Publishes effort = 0.001 * tick on every joint, NaN at tick 50.
class NanController final : public Component {
 public:
  void declare(Declarations& d) override {
    d.input(state_, "robot_state");
    d.output(command_, "joint_command");
  }
  void activate() override {
    command_.preallocate([](msg::JointCommand& c) { c.effort().reserve(msg::MAX_JOINTS); });
  }
  UpdateStatus update(const Tick& tick) noexcept override {
    const msg::RobotState* state = state_.get();
    if (!state) return UpdateStatus::ok;
    msg::JointCommand& command = command_.sample();
    command.mode(msg::COMMAND_EFFORT);
    const double value = tick.index == 50 ? std::nan("") : 0.001 * static_cast<double>(tick.index);
    command.effort().assign(state->joint_position().size(), value);
    command_.publish();
    return UpdateStatus::ok;
  }

 private:
  InputPort<msg::RobotState> state_;
  OutputPort<msg::JointCommand> command_;
};
}  // namespace

TEST(PlantStand, NanCommandIsNotAppliedButCountedAndReported) {
  const std::string xml =
      "<deployment name=\"nan\" period=\"0.001\" mode=\"lockstep\" duration=\"0.06\" root=\"..\">\n"
      "<process name=\"p\">\n"
      "<component name=\"plant\" plugin=\"simbody_plant\"><param name=\"robot\" value=\"sim/robots/hrp2/robot.xml\"/>"
      "<param name=\"fall_height\" value=\"-10\"/></component>\n"
      "<component name=\"controller\" plugin=\"nan_controller\"/>\n"
      "<component name=\"probe\" plugin=\"probe\"/>\n"
      "</process>\n</deployment>";
  std::map<std::uint64_t, Snapshot> snapshots{{50, {}}, {51, {}}, {52, {}}};
  ExecutorOptions options = local_options();
  options.builtin_plugins["probe"] = [&snapshots] { return std::make_unique<Probe>(&snapshots); };
  options.builtin_plugins["nan_controller"] = [] { return std::make_unique<NanController>(); };
  Executor executor(parse_deployment(xml, "nan.xml", test::source("deploy")), options);
  executor.setup();
  const RunResult result = executor.run();
  ASSERT_FALSE(result.failed) << result.failure;
  // Tick 51 integrates with the command of tick 50 (NaN): the one of tick 49 is held.
  ASSERT_EQ(snapshots[51].effort.size(), 30u);
  for (std::size_t j = 0; j < 30; ++j) {
    EXPECT_TRUE(std::isfinite(snapshots[51].effort[j]));
    EXPECT_DOUBLE_EQ(snapshots[51].effort[j], 0.049);
    EXPECT_DOUBLE_EQ(snapshots[52].effort[j], 0.051);   // the next valid one is applied again
  }
  std::string message;
  for (const auto& report : executor.reports())
    if (report.name == "plant") message = report.message;
  std::printf("plant reported: %s\n", message.c_str());
  EXPECT_NE(message.find("tick 50 rejected (NaN or Inf value"), std::string::npos) << message;
  EXPECT_NE(message.find("1 rejected so far"), std::string::npos) << message;
}

TEST(PlantStand, AFallStopsTheRunWithAVerdict) {
  // Nothing holds the robot (no controller, and a safe command of zero torque): it
  // collapses, and the plant ends the run naming what happened.
  const std::string xml =
      "<deployment name=\"fall\" period=\"0.001\" mode=\"lockstep\" duration=\"5\" root=\"..\">\n"
      "<process name=\"p\">\n"
      "<component name=\"plant\" plugin=\"simbody_plant\"><param name=\"robot\" value=\"sim/robots/hrp2/robot.xml\"/>"
      "<param name=\"rotor_inertia\" value=\"0.05\"/><param name=\"joint_damping\" value=\"2\"/>"
      "<param name=\"on_command_loss\" value=\"zero\"/></component>\n"
      "</process>\n</deployment>";
  Executor executor(parse_deployment(xml, "fall.xml", test::source("deploy")), local_options());
  executor.setup();
  const RunResult result = executor.run();
  ASSERT_FALSE(result.failed) << result.failure;
  EXPECT_EQ(result.stopped_by, "component plant");
  EXPECT_EQ(result.verdict.rfind("fall: ", 0), 0u) << result.verdict;
  EXPECT_LT(result.ticks, 5000u);
  std::printf("verdict after %llu ticks: %s\n", static_cast<unsigned long long>(result.ticks),
              result.verdict.c_str());
}
