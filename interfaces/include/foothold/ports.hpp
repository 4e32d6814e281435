// Typed ports. A component owns InputPort<T>/OutputPort<T> members and declares them (name,
// type, options) in `declare()`; the executor binds each to the topic channel named in the
// deployment (the port name unless remapped). Reading and writing are plain memory accesses
// on preallocated samples: no allocation, no locking, no DDS call in `update()`.
#pragma once

#include <cstdint>
#include <utility>

#include "foothold/messages.hpp"

namespace foothold {

/// The last two samples published on a topic in this process, with their ticks. Two slots are
/// enough for the executor's rule that an input reads the sample of tick k or k-1: the writer
/// always fills the older slot, so the newest stays readable while the next one is written.
template <class T>
struct TopicSlots {
  T sample[2];
  std::uint64_t tick[2] = {0, 0};
  bool valid[2] = {false, false};
  int newest = -1;             // index of the newest valid slot, -1 when none

  /// The slot the next publication goes to (the older one). Its content is stale.
  T& writable() { return sample[newest == 0 ? 1 : 0]; }

  /// Makes the writable slot the newest one, stamped with `at_tick`.
  void commit(std::uint64_t at_tick) {
    const int slot = newest == 0 ? 1 : 0;
    tick[slot] = at_tick;
    valid[slot] = true;
    newest = slot;
  }

  /// The newest sample whose tick is <= `max_tick`, or nullptr.
  const T* at_most(std::uint64_t max_tick, std::uint64_t* found_tick = nullptr) const {
    if (newest < 0) return nullptr;
    for (int slot : {newest, 1 - newest}) {
      if (valid[slot] && tick[slot] <= max_tick) {
        if (found_tick) *found_tick = tick[slot];
        return &sample[slot];
      }
    }
    return nullptr;
  }
};

/// How an input relates to the tick that reads it.
struct InputOptions {
  /// 0: read the sample of the current tick (the writer runs first: direct feed-through);
  /// 1: read the sample of the previous tick (breaks a loop, e.g. the plant's command input).
  int delay = 0;
  /// In lockstep, wait for the expected tick's sample before running. Asynchronous inputs
  /// (operator commands) are read as they come and never waited for.
  bool synchronous = true;
};

/// State shared by both port kinds; the executor drives it (select/begin_tick) through the
/// type-erased operations of the message registry, so a port has no virtual functions.
class PortBase {
 public:
  bool bound() const { return slots_ != nullptr; }

  // --- executor side -------------------------------------------------------------------
  void bind(void* slots) { slots_ = slots; }
  void* slots() const { return slots_; }
  /// Input: makes `sample` (of tick `sample_tick`, may be null) the one `update()` sees.
  void set_current(const void* sample, std::uint64_t sample_tick, std::uint64_t expected_tick) {
    current_ = sample;
    current_tick_ = sample_tick;
    expected_tick_ = expected_tick;
  }
  /// Output: opens the publication window of one tick.
  void begin_tick(std::uint64_t tick, double time) {
    tick_ = tick;
    time_ = time;
    published_ = false;
  }
  bool published() const { return published_; }

 protected:
  void* slots_ = nullptr;
  const void* current_ = nullptr;
  std::uint64_t current_tick_ = 0;
  std::uint64_t expected_tick_ = 0;
  std::uint64_t tick_ = 0;
  double time_ = 0.0;
  bool published_ = false;
};

/// Input of topic type T. `get()` is valid during `update()` only.
template <class T>
class InputPort final : public PortBase {
 public:
  using Message = T;
  /// The sample this update should see (latest with tick <= the expected tick), or nullptr
  /// when nothing has been published yet.
  const T* get() const { return static_cast<const T*>(current_); }
  /// True when `get()` is the sample of exactly the expected tick (not an older one held).
  /// For an input written outside the deployment, or from another process in realtime mode,
  /// ticks are the writer's own: true when the sample arrived since the previous update.
  bool fresh() const { return current_ != nullptr && current_tick_ == expected_tick_; }
  /// Tick of the sample returned by `get()`.
  std::uint64_t sample_tick() const { return current_tick_; }
};

/// Output of topic type T. Fill `sample()` then `publish()`: the executor stamps `tick` and
/// `sim_time` and forwards the sample to local readers and, when matched, to DDS.
template <class T>
class OutputPort final : public PortBase {
 public:
  using Message = T;
  /// The buffer of the next publication, preallocated; its previous content is stale
  /// (a sample published two publications ago), so fill every field you publish.
  T& sample() { return static_cast<TopicSlots<T>*>(slots_)->writable(); }
  /// Applies `prepare(T&)` to every buffer the port may hand out (both slots), e.g. to
  /// reserve sequence capacities in `activate()` so that `update()` does not allocate.
  template <class Prepare>
  void preallocate(Prepare&& prepare) {
    auto* slots = static_cast<TopicSlots<T>*>(slots_);
    prepare(slots->sample[0]);
    prepare(slots->sample[1]);
  }
  /// Publishes `sample()` at the current tick. At most one publication per tick.
  void publish() {
    if (published_) return;
    T& s = sample();
    s.tick(tick_);
    s.sim_time(time_);
    static_cast<TopicSlots<T>*>(slots_)->commit(tick_);
    published_ = true;
  }
};

}  // namespace foothold
