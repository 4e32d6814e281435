// Malformed samples written on every foothold topic type by a raw DDS writer (same type name,
// arbitrary bytes) to a real executor's DDS readers: seeded mutations of valid CDR (flipped,
// cut, grown, garbage, huge sequence lengths) and well-formed samples carrying NaN, Inf,
// out-of-range enumerations or inconsistent sizes. Every sample sent is accounted for: it
// reaches the component (and then passes the checks a component relies on), or it is counted
// as rejected on the reader's status, named with its topic. No crash, no hang, none lost.
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <cstring>
#include <limits>
#include <memory>
#include <random>
#include <regex>
#include <thread>

#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/log/Log.hpp>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/topic/Topic.hpp>
#include <fastdds/dds/topic/TopicDataType.hpp>
#include <fastdds/dds/topic/TypeSupport.hpp>
#include <fastrtps/rtps/common/SerializedPayload.h>

#include "foothold/component.hpp"
#include "foothold/messages.hpp"
#include "foothold/runtime/dds_node.hpp"
#include "foothold/runtime/executor.hpp"

using namespace foothold;
using namespace foothold::runtime;
namespace fdds = eprosima::fastdds::dds;
using eprosima::fastrtps::rtps::SerializedPayload_t;

namespace {

constexpr int kDomain = 73;   // not used by the other tests
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

/// A type support that sends the bytes it is given, under a foothold type's name.
struct RawSample {
  std::vector<std::uint8_t> bytes;   // encapsulation included
};
class RawType final : public fdds::TopicDataType {
 public:
  RawType(const std::string& name, std::uint32_t max_size) {
    setName(name.c_str());
    m_typeSize = max_size;
    m_isGetKeyDefined = false;
  }
  bool serialize(void* data, SerializedPayload_t* payload) override {
    const auto& bytes = static_cast<RawSample*>(data)->bytes;
    if (bytes.size() > payload->max_size) return false;
    std::memcpy(payload->data, bytes.data(), bytes.size());
    payload->length = static_cast<std::uint32_t>(bytes.size());
    payload->encapsulation = CDR_LE;
    return true;
  }
  bool deserialize(SerializedPayload_t*, void*) override { return false; }
  std::function<std::uint32_t()> getSerializedSizeProvider(void* data) override {
    return [data] { return static_cast<std::uint32_t>(static_cast<RawSample*>(data)->bytes.size()); };
  }
  void* createData() override { return new RawSample; }
  void deleteData(void* data) override { delete static_cast<RawSample*>(data); }
  bool getKey(void*, eprosima::fastrtps::rtps::InstanceHandle_t*, bool) override { return false; }
};

template <class T>
std::vector<std::uint8_t> to_cdr(T& sample) {
  typename MessageTraits<T>::PubSubType support;
  SerializedPayload_t payload(support.getSerializedSizeProvider(&sample)() + 8);
  EXPECT_TRUE(support.serialize(&sample, &payload));
  return {payload.data, payload.data + payload.length};
}

// ---- what a component relies on, checked here independently of sample_check.cpp ----------
bool all_finite(const std::vector<double>& values) {
  for (double v : values)
    if (!std::isfinite(v)) return false;
  return true;
}
bool sane(const msg::RobotState& s) {
  return s.joint_position().size() == s.joint_velocity().size() && all_finite(s.joint_position()) &&
         all_finite(s.joint_velocity()) && std::isfinite(s.base_pose().position()[2]);
}
bool sane(const msg::JointCommand& s) {
  return all_finite(s.effort()) && static_cast<unsigned>(s.mode()) <= msg::COMMAND_POSITION;
}
bool sane(const msg::HqpProblem& s) {
  return all_finite(s.a()) && s.a().size() == s.lower().size() * s.num_variables();
}
bool sane(const msg::WalkingCommand& s) { return std::isfinite(s.forward_velocity()); }
template <class T>
bool sane(const T&) { return true; }

/// Reads one topic; counts what reached it and what should never have.
template <class T>
struct Watched {
  InputPort<T> port;
  std::atomic<int> delivered{0}, insane{0};
  void read() {
    if (!port.get() || !port.fresh()) return;
    ++delivered;
    if (!sane(*port.get())) ++insane;
  }
};

class Probe final : public Component {
 public:
  void declare(Declarations& d) override {
    d.input(state.port, "fuzz_robot_state", {0, false});
    d.input(command.port, "fuzz_joint_command", {0, false});
    d.input(contacts.port, "fuzz_contacts", {0, false});
    d.input(walking.port, "fuzz_walking_command", {0, false});
    d.input(reference.port, "fuzz_walking_reference", {0, false});
    d.input(walking_status.port, "fuzz_walking_status", {0, false});
    d.input(problem.port, "fuzz_hqp_problem", {0, false});
    d.input(solution.port, "fuzz_hqp_solution", {0, false});
  }
  UpdateStatus update(const Tick&) noexcept override {
    state.read();
    command.read();
    contacts.read();
    walking.read();
    reference.read();
    walking_status.read();
    problem.read();
    solution.read();
    return UpdateStatus::ok;
  }
  int delivered() const {
    return state.delivered + command.delivered + contacts.delivered + walking.delivered +
           reference.delivered + walking_status.delivered + problem.delivered + solution.delivered;
  }
  int insane() const {
    return state.insane + command.insane + contacts.insane + walking.insane + reference.insane +
           walking_status.insane + problem.insane + solution.insane;
  }
  Watched<msg::RobotState> state;
  Watched<msg::JointCommand> command;
  Watched<msg::ContactSet> contacts;
  Watched<msg::WalkingCommand> walking;
  Watched<msg::WalkingReference> reference;
  Watched<msg::WalkingStatus> walking_status;
  Watched<msg::HqpProblem> problem;
  Watched<msg::HqpSolution> solution;
};

// ---- valid samples of each type, and their well-formed but wrong variants ---------------
msg::RobotState robot_state() {
  msg::RobotState s;
  s.base_pose().orientation() = {1, 0, 0, 0};
  s.joint_position().assign(30, 0.1);
  s.joint_velocity().assign(30, 0.0);
  s.joint_effort().assign(30, 1.0);
  s.contact_wrenches().resize(2);
  return s;
}
msg::HqpProblem hqp_problem() {
  msg::HqpProblem p;
  p.num_variables(3);
  msg::HqpLevel level;
  level.first_row(0);
  level.row_count(2);
  level.name("task");
  p.levels().push_back(level);
  p.a() = {1, 0, 0, 0, 1, 0};
  p.lower() = {0, 0};
  p.upper() = {0, 0};
  p.equality() = {true, true};
  return p;
}

/// Well-formed CDR the executor must reject (field values, not encoding).
std::vector<std::pair<std::string, std::vector<std::uint8_t>>> wrong_values() {
  std::vector<std::pair<std::string, std::vector<std::uint8_t>>> out;
  auto add = [&out](const std::string& type, auto sample) { out.emplace_back(type, to_cdr(sample)); };
  {
    auto s = robot_state();
    s.joint_position()[7] = kNaN;
    add("RobotState", s);
    s = robot_state();
    s.joint_velocity().resize(29);
    add("RobotState", s);
    s = robot_state();
    s.base_pose().orientation() = {0, 0, 0, 0};
    add("RobotState", s);
    s = robot_state();
    s.base_linear_velocity()[1] = kInf;
    add("RobotState", s);
  }
  {
    msg::JointCommand c;
    c.effort().assign(30, 0.0);
    c.effort()[3] = kInf;
    add("JointCommand", c);
    c.effort()[3] = 0.0;
    c.mode(static_cast<msg::CommandMode>(7));
    add("JointCommand", c);
  }
  {
    msg::ContactSet set;
    msg::ContactPoint point;
    point.normal_world() = {0, 0, 2};
    set.points().push_back(point);
    add("ContactSet", set);
  }
  {
    msg::WalkingCommand w;
    w.forward_velocity(kNaN);
    add("WalkingCommand", w);
  }
  {
    msg::WalkingReference r;
    r.left_foot().orientation() = {1, 0, 0, 0};
    r.right_foot().orientation() = {1, 0, 0, 0};
    r.com_position()[2] = kNaN;
    add("WalkingReference", r);
  }
  {
    auto p = hqp_problem();
    p.a()[4] = kNaN;
    add("HqpProblem", p);
    p = hqp_problem();
    p.num_variables(4);   // a no longer rows x variables
    add("HqpProblem", p);
    p = hqp_problem();
    p.levels()[0].row_count(5);
    add("HqpProblem", p);
  }
  {
    msg::HqpSolution solution;
    solution.x() = {1.0, kNaN};
    add("HqpSolution", solution);
  }
  return out;
}

std::vector<std::pair<std::string, std::vector<std::uint8_t>>> valid_samples() {
  std::vector<std::pair<std::string, std::vector<std::uint8_t>>> out;
  auto add = [&out](const std::string& type, auto sample) { out.emplace_back(type, to_cdr(sample)); };
  add("RobotState", robot_state());
  msg::JointCommand c;
  c.effort().assign(30, 1.0);
  add("JointCommand", c);
  msg::ContactSet set;
  msg::ContactPoint point;
  point.normal_world() = {0, 0, 1};
  set.points().push_back(point);
  add("ContactSet", set);
  add("WalkingCommand", msg::WalkingCommand{});
  msg::WalkingReference r;
  r.left_foot().orientation() = {1, 0, 0, 0};
  r.right_foot().orientation() = {1, 0, 0, 0};
  add("WalkingReference", r);
  add("WalkingStatus", msg::WalkingStatus{});
  add("HqpProblem", hqp_problem());
  msg::HqpSolution solution;
  solution.x() = {1.0, 2.0};
  add("HqpSolution", solution);
  return out;
}

/// Flipped bytes, a cut, growth, garbage, or a 32-bit field (often a sequence length) made huge.
std::vector<std::uint8_t> mutate(std::vector<std::uint8_t> bytes, std::mt19937& random) {
  switch (random() % 5) {
    case 0:
      for (int k = 0; k < 1 + static_cast<int>(random() % 8); ++k)
        bytes[4 + random() % (bytes.size() - 4)] = static_cast<std::uint8_t>(random());
      break;
    case 1: bytes.resize(4 + random() % (bytes.size() - 4)); break;
    case 2:
      for (int k = 0; k < 1 + static_cast<int>(random() % 64); ++k)
        bytes.push_back(static_cast<std::uint8_t>(random()));
      break;
    case 3:
      bytes.resize(4 + random() % 256);
      for (std::size_t k = 4; k < bytes.size(); ++k) bytes[k] = static_cast<std::uint8_t>(random());
      break;
    default: {
      const std::size_t at = 4 + 4 * (random() % ((bytes.size() - 4) / 4));
      const std::uint32_t huge = random() % 2 ? 0xFFFFFFFFu : 65u + random() % 100000u;
      if (at + 4 <= bytes.size()) std::memcpy(&bytes[at], &huge, 4);
    }
  }
  return bytes;
}

std::string topic_of(const std::string& type) {
  static const std::map<std::string, std::string> topics = {
      {"RobotState", "fuzz_robot_state"},       {"JointCommand", "fuzz_joint_command"},
      {"ContactSet", "fuzz_contacts"},          {"WalkingCommand", "fuzz_walking_command"},
      {"WalkingReference", "fuzz_walking_reference"}, {"WalkingStatus", "fuzz_walking_status"},
      {"HqpProblem", "fuzz_hqp_problem"},       {"HqpSolution", "fuzz_hqp_solution"}};
  return topics.at(type);
}

/// The largest sample of a type (encapsulation included): Fast DDS drops a longer payload
/// where it receives it, before any type support sees it.
std::uint32_t max_size(const std::string& type) {
  auto size = [](auto support) { return support.m_typeSize; };
  if (type == "RobotState") return size(msg::RobotStatePubSubType{});
  if (type == "JointCommand") return size(msg::JointCommandPubSubType{});
  if (type == "ContactSet") return size(msg::ContactSetPubSubType{});
  if (type == "WalkingCommand") return size(msg::WalkingCommandPubSubType{});
  if (type == "WalkingReference") return size(msg::WalkingReferencePubSubType{});
  if (type == "WalkingStatus") return size(msg::WalkingStatusPubSubType{});
  if (type == "HqpProblem") return size(msg::HqpProblemPubSubType{});
  return size(msg::HqpSolutionPubSubType{});
}

/// The raw writers, one per topic, on a participant of their own.
class RawWriters {
 public:
  RawWriters() : node_(kDomain, Transport::localhost, "fuzz/raw_writer") {}
  fdds::DataWriter& writer(const std::string& type) {
    auto found = writers_.find(type);
    if (found != writers_.end()) return *found->second;
    const std::string type_name = "foothold::msg::" + type;
    fdds::TypeSupport support(new RawType(type_name, 1u << 20));
    EXPECT_EQ(support.register_type(&node_.participant()), ReturnCode_t::RETCODE_OK);
    fdds::Topic* topic = node_.participant().create_topic(topic_of(type), type_name, fdds::TOPIC_QOS_DEFAULT);
    fdds::Publisher* publisher = node_.participant().create_publisher(fdds::PUBLISHER_QOS_DEFAULT);
    fdds::DataWriterQos qos = fdds::DATAWRITER_QOS_DEFAULT;
    qos.reliability().kind = fdds::RELIABLE_RELIABILITY_QOS;
    qos.history().kind = fdds::KEEP_ALL_HISTORY_QOS;
    fdds::DataWriter* w = publisher->create_datawriter(topic, qos);
    EXPECT_NE(w, nullptr);
    writers_[type] = w;
    return *w;
  }

 private:
  DdsNode node_;
  std::map<std::string, fdds::DataWriter*> writers_;
};

template <class Condition>
bool wait_for(Condition done, double seconds) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
  while (!done()) {
    if (std::chrono::steady_clock::now() > deadline) return false;
    std::this_thread::sleep_for(std::chrono::microseconds(200));
  }
  return true;
}

}  // namespace

TEST(CdrFuzz, EveryMalformedSampleOnEveryTopicIsDeliveredSaneOrCountedAsRejected) {
  // Fast DDS logs each oversized payload it refuses; the test counts them itself.
  eprosima::fastdds::dds::Log::SetCategoryFilter(std::regex("^(?!RTPS_READER_HISTORY).*"));
  Deployment deployment;
  deployment.name = "cdr_fuzz";
  deployment.domain = kDomain;
  deployment.mode = RunMode::lockstep;
  ProcessConfig process;
  process.name = "reader";
  ComponentConfig probe;
  probe.name = "probe";
  probe.plugin = "fuzz_probe";
  probe.process = process.name;
  process.components.push_back(probe);
  deployment.processes.push_back(process);
  Probe* seen = nullptr;
  ExecutorOptions options;
  options.builtin_plugins["fuzz_probe"] = [&seen] {
    auto p = std::make_unique<Probe>();
    seen = p.get();
    return p;
  };
  testing::internal::CaptureStderr();   // the executor's notices
  Executor executor(deployment, options);
  executor.setup();
  std::thread loop([&] { executor.run(); });
  auto rejected = [&executor] {
    for (const auto& report : executor.reports())
      if (report.name == "probe") return report.rejected_samples;
    return std::uint64_t{0};
  };

  RawWriters raw;
  int sent = 0, lost = 0, dropped_oversized = 0;
  // Each sample is sent alone and must be accounted for before the next one goes.
  auto send = [&](const std::string& type, const std::vector<std::uint8_t>& bytes) {
    fdds::DataWriter& writer = raw.writer(type);
    fdds::PublicationMatchedStatus matched;
    wait_for([&] { writer.get_publication_matched_status(matched); return matched.current_count > 0; }, 5.0);
    const std::uint64_t before = static_cast<std::uint64_t>(seen->delivered()) + rejected();
    RawSample sample{bytes};
    ASSERT_TRUE(writer.write(&sample));
    ++sent;
    // A payload longer than the type's largest sample may be dropped by Fast DDS where it is
    // received (it logs "larger than the history payload size"), before any type support.
    const bool oversized = bytes.size() > max_size(type);
    if (!wait_for([&] { return static_cast<std::uint64_t>(seen->delivered()) + rejected() > before; },
                  oversized ? 0.3 : 2.0)) {
      if (oversized) {
        ++dropped_oversized;
        return;
      }
      ++lost;
      std::printf("lost: a %s sample of %zu bytes, starting", type.c_str(), bytes.size());
      for (std::size_t i = 0; i < std::min<std::size_t>(bytes.size(), 32); ++i) std::printf(" %02x", bytes[i]);
      std::printf("\n");
    }
  };

  for (const auto& [type, bytes] : valid_samples()) send(type, bytes);
  EXPECT_EQ(seen->delivered(), 8) << "every valid sample reaches the component";
  EXPECT_EQ(rejected(), 0u);

  const auto wrong = wrong_values();
  for (const auto& [type, bytes] : wrong) send(type, bytes);
  EXPECT_EQ(rejected(), wrong.size()) << "each well-formed sample with a wrong value is rejected";
  EXPECT_EQ(seen->delivered(), 8);

  std::mt19937 random(20261225);
  const auto valid = valid_samples();
  constexpr int kMutations = 1200;
  for (int k = 0; k < kMutations; ++k) {
    const auto& [type, bytes] = valid[static_cast<std::size_t>(k) % valid.size()];
    send(type, mutate(bytes, random));
  }
  executor.stop();
  loop.join();
  const std::string notices = testing::internal::GetCapturedStderr();
  EXPECT_NE(notices.find("topic 'fuzz_robot_state' read by 'probe': rejected a sample (non-finite "
                         "joint_position)"), std::string::npos) << notices;
  EXPECT_NE(notices.find("topic 'fuzz_hqp_problem' read by 'probe': rejected a sample"),
            std::string::npos) << notices;
  eprosima::fastdds::dds::Log::SetCategoryFilter(std::regex(".*"));
  std::printf("CDR fuzz: %d samples sent on 8 topics: %d delivered, %llu rejected, %d longer "
              "than their type's largest sample dropped by Fast DDS on reception, %d lost\n", sent,
              seen->delivered(), static_cast<unsigned long long>(rejected()), dropped_oversized, lost);
  EXPECT_EQ(lost, 0) << "a sample neither delivered nor counted";
  EXPECT_EQ(seen->insane(), 0) << "a component saw a sample it cannot rely on";
  EXPECT_EQ(static_cast<std::uint64_t>(seen->delivered()) + rejected() + dropped_oversized,
            static_cast<std::uint64_t>(sent));
}
