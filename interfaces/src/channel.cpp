#include "foothold/runtime/channel.hpp"

#include <algorithm>
#include <array>
#include <atomic>

#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastrtps/rtps/common/SerializedPayload.h>

#include <foothold_msgs/commonTypeObject.h>
#include <foothold_msgs/contactTypeObject.h>
#include <foothold_msgs/executorTypeObject.h>
#include <foothold_msgs/hqpTypeObject.h>
#include <foothold_msgs/robotTypeObject.h>
#include <foothold_msgs/walkingTypeObject.h>

#include "foothold/messages.hpp"
#include "foothold/ports.hpp"
#include "foothold/runtime/lockstep_ring.hpp"
#include "foothold/runtime/sample_check.hpp"

namespace foothold::runtime {
namespace {

/// Samples received over DDS wait here until the tick that may see them (lockstep) comes.
constexpr std::size_t kReceiveQueue = 16;

/// The generated type support, except that a sample it cannot decode (a length beyond the
/// payload, a boolean that is neither 0 nor 1: Fast CDR throws several exception types and the
/// generated code catches only one) is dropped and counted instead of escaping into Fast DDS.
template <class T>
class CheckedTypeSupport final : public MessageTraits<T>::PubSubType {
 public:
  using Base = typename MessageTraits<T>::PubSubType;
  bool deserialize(eprosima::fastrtps::rtps::SerializedPayload_t* payload, void* data) override {
    try {
      if (Base::deserialize(payload, data)) return true;
    } catch (...) {
    }
    undecodable.fetch_add(1, std::memory_order_relaxed);
    return false;
  }
  static inline std::atomic<std::uint64_t> undecodable{0};
};

/// A SerializedPayload_t over memory the caller owns (a recording's buffer, a lockstep
/// ring's slot), handed back on every path, exceptions included, before its destructor.
struct BorrowedPayload {
  eprosima::fastrtps::rtps::SerializedPayload_t payload;
  BorrowedPayload(std::uint8_t* data, std::size_t capacity, std::size_t length = 0) {
    payload.data = data;
    payload.max_size = static_cast<std::uint32_t>(capacity);
    payload.length = static_cast<std::uint32_t>(length);
  }
  ~BorrowedPayload() {
    payload.data = nullptr;
    payload.max_size = 0;
  }
};

template <class T>
class TypedChannel final : public Channel {
 public:
  explicit TypedChannel(const std::string& topic)
      : Channel(topic, MessageTraits<T>::type_name) {}

  void* slots() override { return &slots_; }

  const void* at_most(std::uint64_t max_tick, std::uint64_t* found_tick) const override {
    return slots_.at_most(max_tick, found_tick);
  }

  bool newest_tick(std::uint64_t* tick) const override {
    if (slots_.newest < 0) return false;
    *tick = slots_.tick[slots_.newest];
    return true;
  }

  bool write_newest(eprosima::fastdds::dds::DataWriter& writer) override {
    if (slots_.newest < 0) return false;
    return writer.write(&slots_.sample[slots_.newest]);
  }

  int receive(eprosima::fastdds::dds::DataReader& reader, std::uint64_t visible_tick,
              bool respect_ticks) override {
    // Take what arrived (bounded by the queue: the rest stays in the reader's history, which
    // in lockstep back-pressures the writer through reliable KEEP_ALL QoS). Without ticks to
    // respect (real time) the queue is emptied into the slots as often as it fills, so that
    // after a stall the component sees the newest sample, not the 16th oldest.
    eprosima::fastdds::dds::SampleInfo info;
    int made_visible = 0;
    for (bool taken = true; taken;) {
      taken = false;
      while (queued_ < kReceiveQueue) {
        T& into = queue_[(head_ + queued_) % kReceiveQueue];
        if (reader.take_next_sample(&into, &info) != ReturnCode_t::RETCODE_OK) break;
        taken = true;
        if (!info.valid_data) continue;
        count_gap(info);
        if (accept(into)) enqueue(info.source_timestamp.to_ns());
      }
      made_visible += make_visible(visible_tick, respect_ticks);
      if (respect_ticks) break;
    }
    return made_visible;
  }

  int receive(LockstepRing& ring, std::uint64_t visible_tick) override {
    std::size_t length = 0;
    while (queued_ < kReceiveQueue) {
      const std::uint8_t* bytes = ring.peek(&length);
      if (!bytes) break;
      T& into = queue_[(head_ + queued_) % kReceiveQueue];
      // The slot is read in place (the payload only borrows it), then given back.
      BorrowedPayload borrowed(const_cast<std::uint8_t*>(bytes), length, length);
      const bool decoded = checked_.deserialize(&borrowed.payload, &into);
      ring.release();
      if (decoded && accept(into)) enqueue(0);
    }
    return make_visible(visible_tick, true);
  }

  void discard(eprosima::fastdds::dds::DataReader& reader) override {
    eprosima::fastdds::dds::SampleInfo info;
    while (reader.take_next_sample(&dropped_, &info) == ReturnCode_t::RETCODE_OK) {
    }
  }

  std::size_t max_serialized_size() const override {
    return T::getMaxCdrSerializedSize() + 4u;   // + the encapsulation
  }

  /// False (and counted) for a sample that would never reach a component.
  bool accept(const T& sample) {
    if (const char* why = check_sample(sample)) {
      ++rejected_samples_;
      last_rejection_ = why;
      return false;
    }
    return true;
  }

  void enqueue(std::int64_t source_ns) {
    source_ns_[(head_ + queued_) % kReceiveQueue] = source_ns;
    ++queued_;
  }

  /// Moves queued samples (all, or those with tick <= visible_tick) into the slots.
  int make_visible(std::uint64_t visible_tick, bool respect_ticks) {
    int made_visible = 0;
    while (queued_ > 0) {
      T& next = queue_[head_];
      if (respect_ticks && next.tick() > visible_tick) break;
      T& slot = slots_.writable();
      std::swap(slot, next);  // buffers change hands: no copy, no allocation
      slots_.commit(slot.tick());
      newest_source_ns_ = source_ns_[head_];
      head_ = (head_ + 1) % kReceiveQueue;
      --queued_;
      ++made_visible;
    }
    arrivals_ += static_cast<std::uint64_t>(made_visible);
    return made_visible;
  }

  /// Counts the sequence numbers skipped since this writer's previous sample. A few writers
  /// are followed at once (one per process that writes the topic: a restarted writer is a new
  /// one), in a fixed table: no allocation.
  void count_gap(const eprosima::fastdds::dds::SampleInfo& info) {
    const auto& guid = info.sample_identity.writer_guid();
    const std::uint64_t sequence = info.sample_identity.sequence_number().to64long();
    WriterSequence* entry = nullptr;
    for (auto& w : writers_)
      if (w.used && w.guid == guid) entry = &w;
    if (!entry) {   // a new writer takes a free entry, else the one heard from least recently
      entry = &writers_[0];
      for (auto& w : writers_)
        if (!w.used || w.heard < entry->heard) entry = &w;
      entry->used = true;
      entry->guid = guid;
      entry->last = sequence - 1;   // what came before this reader matched is not a loss
    }
    if (sequence > entry->last + 1) lost_samples_ += sequence - entry->last - 1;
    if (sequence > entry->last) entry->last = sequence;
    entry->heard = ++heard_;
  }

  std::uint64_t undecodable_samples() const override {
    return CheckedTypeSupport<T>::undecodable.load(std::memory_order_relaxed);
  }

  std::size_t serialized_size_newest() const override {
    if (slots_.newest < 0) return 0;
    // The generated size function (no std::function, no allocation) + the encapsulation.
    return T::getCdrSerializedSize(slots_.sample[slots_.newest]) + 4u;
  }

  std::size_t serialize_newest_into(std::uint8_t* out, std::size_t capacity) override {
    if (slots_.newest < 0) return 0;
    // The PubSubType's own serializer, so the bytes are exactly what DDS sends, into the
    // caller's memory.
    BorrowedPayload borrowed(out, capacity);
    try {
      if (!checked_.serialize(&slots_.sample[slots_.newest], &borrowed.payload)) return 0;
    } catch (...) {
      return 0;
    }
    return borrowed.payload.length;
  }

 private:
  TopicSlots<T> slots_;
  std::array<T, kReceiveQueue> queue_;
  std::array<std::int64_t, kReceiveQueue> source_ns_{};   // source timestamps of queue_
  std::size_t head_ = 0;
  std::size_t queued_ = 0;
  struct WriterSequence {
    bool used = false;
    eprosima::fastrtps::rtps::GUID_t guid;
    std::uint64_t last = 0;    // the newest sequence number received from it
    std::uint64_t heard = 0;   // when, in received samples
  };
  std::array<WriterSequence, 4> writers_{};
  std::uint64_t heard_ = 0;
  CheckedTypeSupport<T> checked_;   // serializes, and decodes what a lockstep ring carries
  T dropped_;                       // where discard() takes samples
};

template <class T>
MessageType message_type() {
  return MessageType{
      MessageTraits<T>::type_name,
      [](const std::string& topic) -> std::unique_ptr<Channel> {
        return std::make_unique<TypedChannel<T>>(topic);
      },
      []() -> eprosima::fastdds::dds::TopicDataType* {
        auto* support = new CheckedTypeSupport<T>();
        // The TypeObjects stay local (foothold echo builds dynamic types from them) and are
        // not sent in discovery: Fast DDS 2.9 crashes while building dynamic types from
        // discovered TypeObjects that hold sequences of structs.
        support->auto_fill_type_object(false);
        support->auto_fill_type_information(false);
        return support;
      }};
}

const std::vector<MessageType>& registry() {
  static const std::vector<MessageType> types = {
      message_type<msg::RobotState>(),      message_type<msg::JointCommand>(),
      message_type<msg::ContactSet>(),      message_type<msg::WalkingCommand>(),
      message_type<msg::WalkingReference>(), message_type<msg::WalkingStatus>(),
      message_type<msg::HqpProblem>(),
      message_type<msg::HqpSolution>(),     message_type<msg::ComponentStatus>(),
      message_type<msg::ExecutorRequest>(), message_type<msg::ExecutorReply>()};
  return types;
}

}  // namespace

Channel::~Channel() = default;

void Channel::note_matched_writer(const Guid& writer) {
  std::lock_guard<std::mutex> lock(matched_mutex_);
  if (std::find(matched_writers_.begin(), matched_writers_.end(), writer) == matched_writers_.end())
    matched_writers_.push_back(writer);
}

std::vector<Guid> Channel::matched_writers() const {
  std::lock_guard<std::mutex> lock(matched_mutex_);
  return matched_writers_;
}

const MessageType* find_message_type(const std::string& type_name) {
  for (const auto& type : registry())
    if (type.type_name == type_name) return &type;
  return nullptr;
}

void register_type_objects() {
  static const bool registered = [] {
    registercommonTypes();
    registerrobotTypes();
    registercontactTypes();
    registerwalkingTypes();
    registerhqpTypes();
    registerexecutorTypes();
    return true;
  }();
  (void)registered;
}

std::vector<std::string> message_type_names() {
  std::vector<std::string> names;
  for (const auto& type : registry()) names.push_back(type.type_name);
  return names;
}

}  // namespace foothold::runtime
