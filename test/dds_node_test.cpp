// The QoS contract of foothold's DDS data-flow topics, on real Fast DDS participants over the
// localhost-only transport.
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <thread>

#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/topic/Topic.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/DataReaderListener.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>

#include "foothold/messages.hpp"
#include "foothold/runtime/channel.hpp"
#include "foothold/runtime/dds_node.hpp"

using namespace foothold;
using namespace foothold::runtime;
namespace fdds = eprosima::fastdds::dds;

namespace {

class RequestCounter final : public fdds::DataReaderListener {
 public:
  void on_data_available(fdds::DataReader* reader) override {
    msg::ExecutorRequest request;
    fdds::SampleInfo info;
    while (reader->take_next_sample(&request, &info) == ReturnCode_t::RETCODE_OK) {
      if (info.valid_data) {
        last_tick = request.tick();
        ++samples;
      }
    }
  }
  std::atomic<int> samples{0};
  std::atomic<unsigned long long> last_tick{0};
};

// Waits up to `seconds` for `done`.
template <typename Condition>
bool wait_for(Condition done, double seconds) {
  const auto deadline =
      std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
  while (!done()) {
    if (std::chrono::steady_clock::now() > deadline) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  return true;
}

constexpr int kDomain = 71;  // not used by the deployments of the other tests

}  // namespace

// The two sides of a cross-process edge match separately: a lockstep writer may write tick 0
// before the reader of the other process has matched it. That sample must still arrive
// (lost, both processes waited for each other until the lockstep timeout: 4 of 40 runs of
// the one-vs-three-processes test). Here the reader is created only after the write.
TEST(DdsNode, ALockstepReaderMatchedAfterTheWriteStillGetsTheSample) {
  QosSettings lockstep;
  lockstep.kind = QosKind::control;
  lockstep.mode = RunMode::lockstep;
  const char* type = MessageTraits<msg::ExecutorRequest>::type_name;
  DdsNode writer_node(kDomain, Transport::localhost, "foothold/test/writer");
  fdds::DataWriter* writer = writer_node.create_plain_writer("late_reader", type, lockstep);
  msg::ExecutorRequest request;
  request.tick(7);
  ASSERT_TRUE(writer->write(&request));

  RequestCounter counter;
  DdsNode reader_node(kDomain, Transport::localhost, "foothold/test/reader");
  reader_node.create_plain_reader("late_reader", type, lockstep, &counter);
  ASSERT_TRUE(wait_for([&] { return counter.samples.load() > 0; }, 10.0))
      << "the sample written before the reader matched was lost";
  EXPECT_EQ(counter.samples.load(), 1);
  EXPECT_EQ(counter.last_tick.load(), 7u);
}

// A reader of a topic written outside the deployment (a tool's writer with the DDS defaults)
// asks for nothing a VOLATILE writer does not offer, and so matches it.
TEST(DdsNode, AReaderOfAForeignWriterMatchesAVolatileWriter) {
  QosSettings foreign;
  foreign.kind = QosKind::control;
  foreign.mode = RunMode::lockstep;
  foreign.foreign_writer = true;
  const char* type = MessageTraits<msg::ExecutorRequest>::type_name;
  DdsNode tool_node(kDomain, Transport::localhost, "foothold/test/tool");
  fdds::Topic& topic = tool_node.topic("from_a_tool", type);
  fdds::DataWriterQos tool_qos = fdds::DATAWRITER_QOS_DEFAULT;
  tool_qos.durability().kind = fdds::VOLATILE_DURABILITY_QOS;
  fdds::DataWriter* writer = topic.get_participant()
                                 ->create_publisher(fdds::PUBLISHER_QOS_DEFAULT)
                                 ->create_datawriter(&topic, tool_qos);
  ASSERT_NE(writer, nullptr);

  RequestCounter counter;
  DdsNode reader_node(kDomain, Transport::localhost, "foothold/test/reader");
  fdds::DataReader* reader =
      reader_node.create_plain_reader("from_a_tool", type, foreign, &counter);
  EXPECT_TRUE(wait_for(
      [&] {
        fdds::SubscriptionMatchedStatus status;
        reader->get_subscription_matched_status(status);
        return status.current_count > 0;
      },
      10.0))
      << "the reader did not match a VOLATILE writer";
}

// Realtime topics keep 32 samples on both sides and the executor counts, per channel, the
// samples a writer wrote that never reached the reader (gaps in its sequence numbers). A
// burst that fits in the history loses nothing; one that overflows it before the reader
// takes anything loses exactly what was replaced, and every sample written is either
// received or counted lost.
TEST(DdsNode, RealtimeChannelsCountWhatTheirHistoryCouldNotKeep) {
  QosSettings realtime;
  realtime.kind = QosKind::control;
  realtime.mode = RunMode::realtime;
  const MessageType* type = find_message_type(MessageTraits<msg::WalkingCommand>::type_name);
  ASSERT_NE(type, nullptr);
  auto out = type->make_channel("realtime_burst");
  auto in = type->make_channel("realtime_burst");
  DdsNode writer_node(kDomain, Transport::localhost, "foothold/test/burst_writer");
  DdsNode reader_node(kDomain, Transport::localhost, "foothold/test/burst_reader");
  writer_node.create_writer(*out, realtime);
  reader_node.create_reader(*in, realtime, nullptr, nullptr);
  ASSERT_TRUE(wait_for([&] { return out->matched_readers.load() > 0; }, 10.0));
  msg::WalkingCommand command;
  std::uint64_t written = 0;
  const auto write = [&](int count) {
    for (int i = 0; i < count; ++i) {
      command.tick(++written);
      ASSERT_TRUE(out->dds_writer->write(&command));
    }
  };
  const auto settle_and_take = [&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(500));   // all delivered or replaced
    in->receive(*in->dds_reader, 0, false);
  };
  write(1);   // the reader's first sample: its baseline
  settle_and_take();
  ASSERT_EQ(in->arrivals(), 1u);
  write(20);   // fits in the history
  settle_and_take();
  EXPECT_EQ(in->arrivals(), 21u);
  EXPECT_EQ(in->lost_samples(), 0u);
  write(100);   // overflows it before the reader takes any
  settle_and_take();
  EXPECT_GT(in->lost_samples(), 0u);
  EXPECT_EQ(in->arrivals() + in->lost_samples(), written)
      << in->arrivals() << " received, " << in->lost_samples() << " counted lost";
  std::uint64_t newest = 0;
  ASSERT_TRUE(in->newest_tick(&newest));
  EXPECT_EQ(newest, written);   // the update would use the newest
}
