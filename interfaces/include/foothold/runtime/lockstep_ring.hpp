// The lockstep link between two processes of one machine: a ring of serialized samples in
// POSIX shared memory, one writer and up to kMaxReaders readers, with a futex hand-off.
//
// Why beside DDS: in lockstep a cross-process hop cannot overlap with anything (the plant
// needs the command computed from its own previous state), so its latency is the cost of a
// tick. Through Fast DDS a hop goes writer -> Fast DDS receive thread -> listener -> the
// waiting tick thread (about 65 us here); through the ring the tick thread that waits sees
// the writer's store itself (about 1 us when it spins, about 10 us when it sleeps on the
// futex). DDS keeps discovery, liveliness and the tools; the executor uses a ring only for a
// lockstep edge whose processes share the machine (transports localhost and shm, without
// security), see executor.cpp.
//
// The bytes in a slot are the sample's CDR with its encapsulation, exactly what DDS sends,
// so the reader decodes and checks them as it would a DDS sample. Nothing is lost: a writer
// whose next slot is still unread by some reader waits (lockstep back-pressure, like DDS's
// reliable KEEP_ALL history).
#pragma once

#include <atomic>
#include <chrono>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>

namespace foothold::runtime {

class LockstepRing {
 public:
  static constexpr int kMaxReaders = 4;
  static constexpr std::uint32_t kSlots = 8;

  /// Writer side: creates the segment `name` ("/..."; replaces one left by a dead process)
  /// with slots of `slot_bytes`. Throws std::runtime_error naming the segment on failure.
  static std::unique_ptr<LockstepRing> create(const std::string& name, std::size_t slot_bytes);
  /// Reader side: opens `name` and takes a reader place. Null, with the reason in `why`,
  /// when the segment is not there (yet), is not a ring of this version, or is full.
  static std::unique_ptr<LockstepRing> attach(const std::string& name, std::string* why);
  ~LockstepRing();
  LockstepRing(const LockstepRing&) = delete;
  LockstepRing& operator=(const LockstepRing&) = delete;

  const std::string& name() const { return name_; }
  /// Removes the name (the memory stays until every side has closed it): once its readers
  /// have attached, so that a process killed later leaves nothing in /dev/shm.
  void unlink();
  /// Readers attached so far (writer side).
  int attached_readers() const;
  /// Process ids of the attached readers, for error messages.
  std::string reader_pids() const;

  // Writer side.
  /// The next slot to fill and its capacity, or null if some reader has not read the sample
  /// that slot holds yet (the caller waits with wait_for_space and asks again).
  std::uint8_t* next_slot(std::size_t* capacity);
  /// Makes the filled slot (of `length` bytes) visible and wakes sleeping readers.
  void publish(std::size_t length);
  /// Waits until next_slot can give a slot, at most `timeout`. False on timeout.
  bool wait_for_space(std::chrono::nanoseconds timeout);

  // Reader side.
  /// The oldest sample this reader has not read (null if none) and its length.
  const std::uint8_t* peek(std::size_t* length) const;
  /// Done with the sample peek gave: its slot may be reused.
  void release();
  /// Waits until peek has a sample: spins for `spin`, then sleeps on the futex for the rest
  /// of `timeout`. False on timeout.
  bool wait_for_sample(std::chrono::nanoseconds spin, std::chrono::nanoseconds timeout);

 private:
  struct Header;
  LockstepRing(std::string name, void* memory, std::size_t bytes, int reader);
  std::uint8_t* slot(std::uint32_t index) const;
  static std::size_t segment_bytes_for(std::size_t slot_stride);

  std::string name_;
  void* memory_;
  std::size_t bytes_;
  Header* header_;
  int reader_;   // this side's reader place; -1 on the writer side
  bool unlinked_ = false;
};

}  // namespace foothold::runtime
