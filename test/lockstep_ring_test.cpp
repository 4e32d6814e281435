// The lockstep link (lockstep_ring.hpp): every sample arrives, in order, across processes;
// a writer waits for a reader that is behind and stops waiting for one that left; a reader
// that cannot attach says why; bytes that do not decode never reach a component.
#include <fcntl.h>
#include <sys/mman.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstring>
#include <thread>

#include <gtest/gtest.h>

#include "foothold/messages.hpp"
#include "foothold/ports.hpp"
#include "foothold/runtime/channel.hpp"
#include "foothold/runtime/lockstep_ring.hpp"

using namespace foothold;
using namespace foothold::runtime;

namespace {

std::string unique_name(const char* what) {
  return "/foothold-test-" + std::string(what) + "-" + std::to_string(getpid());
}

/// Sample i: its number, then i % 40 bytes of value i (the lengths vary).
std::size_t fill(std::uint8_t* into, std::uint64_t i) {
  std::memcpy(into, &i, sizeof i);
  const std::size_t extra = i % 40;
  std::memset(into + sizeof i, static_cast<int>(i & 0xff), extra);
  return sizeof i + extra;
}

bool matches(const std::uint8_t* bytes, std::size_t length, std::uint64_t i) {
  std::uint64_t number = 0;
  std::memcpy(&number, bytes, sizeof number);
  if (number != i || length != sizeof i + i % 40) return false;
  for (std::size_t k = sizeof i; k < length; ++k)
    if (bytes[k] != static_cast<std::uint8_t>(i & 0xff)) return false;
  return true;
}

/// The reader's next sample is sample i; it is released.
void expect_next(LockstepRing& reader, std::uint64_t i) {
  std::size_t length = 0;
  const std::uint8_t* bytes = reader.peek(&length);
  ASSERT_NE(bytes, nullptr);
  EXPECT_TRUE(matches(bytes, length, i));
  reader.release();
}

void write_one(LockstepRing& ring, std::uint64_t i) {
  std::size_t capacity = 0;
  std::uint8_t* slot = ring.next_slot(&capacity);
  ASSERT_NE(slot, nullptr);
  ASSERT_GE(capacity, 48u);
  ring.publish(fill(slot, i));
}

}  // namespace

TEST(LockstepRing, CarriesEverySampleInOrderToAnotherProcess) {
  const std::string name = unique_name("order");
  auto writer = LockstepRing::create(name, 64);
  constexpr std::uint64_t kSamples = 2000;
  const pid_t child = fork();
  if (child == 0) {   // the reader: slow now and then, so that the writer must wait
    std::string why;
    auto reader = LockstepRing::attach(name, &why);
    if (!reader) _exit(10);
    for (std::uint64_t i = 0; i < kSamples; ++i) {
      if (!reader->wait_for_sample(std::chrono::microseconds(50), std::chrono::seconds(5))) _exit(11);
      std::size_t length = 0;
      const std::uint8_t* bytes = reader->peek(&length);
      if (!bytes || !matches(bytes, length, i)) _exit(12);
      reader->release();
      if (i % 100 == 0) std::this_thread::sleep_for(std::chrono::milliseconds(2));
    }
    _exit(0);
  }
  for (int i = 0; i < 500 && writer->attached_readers() == 0; ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  ASSERT_EQ(writer->attached_readers(), 1);
  int waits = 0;
  for (std::uint64_t i = 0; i < kSamples; ++i) {
    std::size_t capacity = 0;
    std::uint8_t* slot = writer->next_slot(&capacity);
    if (!slot) {
      ++waits;
      ASSERT_TRUE(writer->wait_for_space(std::chrono::seconds(5))) << "sample " << i;
      slot = writer->next_slot(&capacity);
    }
    ASSERT_NE(slot, nullptr);
    writer->publish(fill(slot, i));
  }
  int status = 0;
  ASSERT_EQ(waitpid(child, &status, 0), child);
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 0) << "10: no attach, 11: a sample never came, 12: wrong sample";
  EXPECT_GT(waits, 0) << "the reader's pauses must have made the writer wait";
}

TEST(LockstepRing, WriterWaitsForAReaderBehindAndNotForOneThatLeft) {
  const std::string name = unique_name("behind");
  auto writer = LockstepRing::create(name, 64);
  std::string why;
  auto reader = LockstepRing::attach(name, &why);
  ASSERT_TRUE(reader) << why;
  for (std::uint64_t i = 0; i < LockstepRing::kSlots; ++i) write_one(*writer, i);
  std::size_t capacity = 0;
  EXPECT_EQ(writer->next_slot(&capacity), nullptr) << "the ring is full of unread samples";
  const auto start = std::chrono::steady_clock::now();
  EXPECT_FALSE(writer->wait_for_space(std::chrono::milliseconds(30)));
  EXPECT_GE(std::chrono::steady_clock::now() - start, std::chrono::milliseconds(30));

  expect_next(*reader, 0);
  EXPECT_TRUE(writer->wait_for_space(std::chrono::milliseconds(30)));
  write_one(*writer, LockstepRing::kSlots);
  EXPECT_EQ(writer->next_slot(&capacity), nullptr);

  reader.reset();   // the reader leaves: nothing holds the writer back any more
  EXPECT_EQ(writer->attached_readers(), 0);
  EXPECT_NE(writer->next_slot(&capacity), nullptr);
}

TEST(LockstepRing, ReaderWakesWhenTheWriterPublishesAndTimesOutOtherwise) {
  const std::string name = unique_name("wake");
  auto writer = LockstepRing::create(name, 64);
  std::string why;
  auto reader = LockstepRing::attach(name, &why);
  ASSERT_TRUE(reader) << why;
  EXPECT_FALSE(reader->wait_for_sample(std::chrono::microseconds(100), std::chrono::milliseconds(20)));
  std::thread later([&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    write_one(*writer, 7);
  });
  // No spin: the reader sleeps on the futex and the publication wakes it, long before the
  // 5 s timeout after which it would find the sample without any wake-up.
  const auto start = std::chrono::steady_clock::now();
  EXPECT_TRUE(reader->wait_for_sample(std::chrono::nanoseconds(0), std::chrono::seconds(5)));
  EXPECT_LT(std::chrono::steady_clock::now() - start, std::chrono::seconds(2));
  later.join();
  expect_next(*reader, 7);
}

TEST(LockstepRing, AttachSaysWhyItCannot) {
  std::string why;
  const std::string absent = unique_name("absent");
  EXPECT_FALSE(LockstepRing::attach(absent, &why));
  EXPECT_NE(why.find(absent), std::string::npos) << why;

  const std::string other = unique_name("other");   // shared memory that is not a ring
  const int fd = shm_open(other.c_str(), O_CREAT | O_RDWR, 0600);
  ASSERT_GE(fd, 0);
  ASSERT_EQ(ftruncate(fd, 4096), 0);
  ASSERT_EQ(write(fd, "not a ring", 10), 10);
  close(fd);
  EXPECT_FALSE(LockstepRing::attach(other, &why));
  EXPECT_NE(why.find("not a foothold lockstep ring"), std::string::npos) << why;
  shm_unlink(other.c_str());

  const std::string crowded = unique_name("crowded");
  auto writer = LockstepRing::create(crowded, 64);
  std::vector<std::unique_ptr<LockstepRing>> readers;
  for (int i = 0; i < LockstepRing::kMaxReaders; ++i) {
    readers.push_back(LockstepRing::attach(crowded, &why));
    ASSERT_TRUE(readers.back()) << why;
  }
  EXPECT_EQ(writer->attached_readers(), LockstepRing::kMaxReaders);
  EXPECT_FALSE(LockstepRing::attach(crowded, &why));
  EXPECT_NE(why.find("readers already"), std::string::npos) << why;

  writer->unlink();   // the name goes; the attached readers keep their ring
  EXPECT_FALSE(LockstepRing::attach(crowded, &why));
  write_one(*writer, 3);
  std::size_t length = 0;
  EXPECT_NE(readers.front()->peek(&length), nullptr);
}

TEST(LockstepRing, ChannelDecodesWhatAnotherChannelSerializedAndRejectsGarbage) {
  const MessageType& type = *find_message_type("foothold::msg::RobotState");
  auto from = type.make_channel("robot_state");
  auto to = type.make_channel("robot_state");
  const std::string name = unique_name("channel");
  auto writer = LockstepRing::create(name, from->max_serialized_size());
  std::string why;
  auto reader = LockstepRing::attach(name, &why);
  ASSERT_TRUE(reader) << why;

  auto& slots = *static_cast<TopicSlots<msg::RobotState>*>(from->slots());
  msg::RobotState& sample = slots.writable();
  sample.tick(42);
  sample.sim_time(0.042);
  sample.base_pose().orientation()[0] = 1.0;
  sample.joint_position().assign(30, 0.25);
  sample.joint_velocity().assign(30, -1.5);
  sample.joint_effort().assign(30, 3.0);
  slots.commit(42);
  std::size_t capacity = 0;
  std::uint8_t* slot = writer->next_slot(&capacity);
  ASSERT_NE(slot, nullptr);
  writer->publish(from->serialize_newest_into(slot, capacity));
  // Garbage that claims a length: decoded and dropped, never made visible.
  slot = writer->next_slot(&capacity);
  ASSERT_NE(slot, nullptr);
  std::memset(slot, 0xff, 64);
  writer->publish(64);

  const std::uint64_t dropped_before = to->rejected_samples() + to->undecodable_samples();
  EXPECT_EQ(to->receive(*reader, 41), 0) << "tick 42 is not visible at tick 41";
  EXPECT_EQ(to->receive(*reader, 42), 1);
  std::uint64_t tick = 0;
  const auto* got = static_cast<const msg::RobotState*>(to->at_most(42, &tick));
  ASSERT_NE(got, nullptr);
  EXPECT_EQ(tick, 42u);
  EXPECT_EQ(*got, sample);
  EXPECT_EQ(to->rejected_samples() + to->undecodable_samples() - dropped_before, 1u)
      << "the garbage sample is counted, not delivered";
  std::size_t length = 0;
  EXPECT_EQ(reader->peek(&length), nullptr) << "both slots were given back";
}
