// A topic as seen by one executor: the in-process samples (TopicSlots) plus, when the topic
// crosses a process boundary, its DDS writer or reader. Created through the message registry
// so that every typed piece of code lives in the runtime library, never in a plugin.
#pragma once

#include <array>
#include <atomic>
#include <cstdint>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "foothold/runtime/lockstep_ring.hpp"

namespace eprosima::fastdds::dds {
class DataWriter;
class DataReader;
class TopicDataType;
}  // namespace eprosima::fastdds::dds

namespace foothold::runtime {

/// A DDS endpoint's GUID (prefix and entity id, 16 bytes).
using Guid = std::array<std::uint8_t, 16>;

class Channel {
 public:
  Channel(std::string topic, std::string type_name)
      : topic_(std::move(topic)), type_name_(std::move(type_name)) {}
  virtual ~Channel();
  Channel(const Channel&) = delete;
  Channel& operator=(const Channel&) = delete;

  const std::string& topic() const { return topic_; }
  const std::string& type_name() const { return type_name_; }

  /// The TopicSlots<T> that ports bind to.
  virtual void* slots() = 0;
  /// Newest sample with tick <= max_tick (nullptr if none) and its tick.
  virtual const void* at_most(std::uint64_t max_tick, std::uint64_t* found_tick) const = 0;
  /// Tick of the newest in-process sample; false when there is none.
  virtual bool newest_tick(std::uint64_t* tick) const = 0;

  /// Writes the newest sample to `writer`. Returns false if DDS refused it.
  virtual bool write_newest(eprosima::fastdds::dds::DataWriter& writer) = 0;
  /// Moves samples that arrived on `reader` into a preallocated queue, then makes visible
  /// every queued sample with tick <= `visible_tick` (all of them when `respect_ticks` is
  /// false). Returns the number of samples made visible. No allocation once warmed up.
  virtual int receive(eprosima::fastdds::dds::DataReader& reader, std::uint64_t visible_tick,
                      bool respect_ticks) = 0;
  /// The lockstep link's side of receive(): moves the samples waiting in `ring` into the
  /// queue (decoded and checked like DDS samples), then makes visible those with tick <=
  /// `visible_tick`. No allocation once warmed up.
  virtual int receive(LockstepRing& ring, std::uint64_t visible_tick) = 0;
  /// Takes and drops what arrived on `reader`: a channel fed by its lockstep link still gets
  /// DDS samples when a tool reads the topic too, and they must not fill the history.
  virtual void discard(eprosima::fastdds::dds::DataReader& reader) = 0;
  /// The largest serialized form of the type (all types are bounded), encapsulation included.
  virtual std::size_t max_serialized_size() const = 0;
  /// Size of the newest sample's serialized form (CDR with its encapsulation), 0 if none.
  virtual std::size_t serialized_size_newest() const = 0;
  /// Writes the newest sample's serialized form (the bytes DDS sends) into `out`; returns
  /// its length, 0 if there is no sample or it does not fit. No allocation (recording).
  virtual std::size_t serialize_newest_into(std::uint8_t* out, std::size_t capacity) = 0;

  // DDS endpoints, owned by the DdsNode; null when the topic stays in-process.
  /// Samples received over DDS and dropped before any component saw them: they failed
  /// check_sample() (sample_check.hpp), the reason of the last one is kept. Tick thread only.
  std::uint64_t rejected_samples() const { return rejected_samples_; }
  /// Samples received over DDS and made visible so far: each reader of the channel compares
  /// it with the count it saw at its previous update to know whether a new one arrived.
  std::uint64_t arrivals() const { return arrivals_; }
  /// Samples that writers in other processes wrote and that never reached this reader: gaps
  /// in each writer's sequence numbers (a sample the writer's or the reader's history
  /// replaced before it was taken). Rejected samples arrived, so they are not lost.
  std::uint64_t lost_samples() const { return lost_samples_; }
  const char* last_rejection() const { return last_rejection_; }
  /// When the writer wrote the newest sample received over DDS (its source timestamp, Unix
  /// time in ns; 0 when none): what the age of a sample from another process is measured by.
  std::int64_t newest_source_time_ns() const { return newest_source_ns_; }
  /// Samples of this channel's type that Fast DDS could not decode at all (malformed CDR),
  /// counted by the type support of every participant of the process.
  virtual std::uint64_t undecodable_samples() const = 0;

  eprosima::fastdds::dds::DataWriter* dds_writer = nullptr;
  eprosima::fastdds::dds::DataReader* dds_reader = nullptr;
  /// Readers matched to dds_writer (kept by the writer's listener).
  std::atomic<int> matched_readers{0};
  /// The lockstep link to or from another process of this machine (lockstep_ring.hpp), when
  /// the executor made one: the writer's side or this process's reader side.
  std::unique_ptr<LockstepRing> lockstep_ring;

  /// Called by the reader's listener (a DDS thread) for every writer that matches it.
  void note_matched_writer(const Guid& writer);
  /// The writers that matched dds_reader so far, oldest first.
  std::vector<Guid> matched_writers() const;

 private:
  std::string topic_;
  std::string type_name_;
  mutable std::mutex matched_mutex_;
  std::vector<Guid> matched_writers_;

 protected:
  std::uint64_t rejected_samples_ = 0;
  std::uint64_t arrivals_ = 0;
  std::uint64_t lost_samples_ = 0;
  std::int64_t newest_source_ns_ = 0;
  const char* last_rejection_ = "";
};

/// Everything the runtime needs to know about one topic type.
struct MessageType {
  std::string type_name;
  std::unique_ptr<Channel> (*make_channel)(const std::string& topic);
  eprosima::fastdds::dds::TopicDataType* (*make_type_support)();
};

/// The registry of foothold's topic types (all of idl/). Null when unknown.
const MessageType* find_message_type(const std::string& type_name);
std::vector<std::string> message_type_names();
/// Registers the TypeObjects of every foothold type with Fast DDS's TypeObjectFactory, so
/// that dynamic types (generic printing) can be built from them. Idempotent.
void register_type_objects();

}  // namespace foothold::runtime
