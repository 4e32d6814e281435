// Streaming recorder: the tick thread copies serialized samples into a preallocated ring; a
// writer thread packs them into compressed MCAP chunks and writes them.
//
// Memory is bounded: the ring (Options::ring_bytes) plus the writer's open chunk and its
// compressed copy (about 2 x chunk_size) plus zstd's state, whatever the run's length. When
// the ring is full the tick thread waits for the writer (counted in ring_waits()): nothing
// is dropped, so a lockstep recording is complete and a real-time one shows the cost as
// overruns. reserve()/commit() do not allocate.
#pragma once

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "foothold/runtime/mcap.hpp"

namespace foothold::runtime {

/// A derived channel of a recording, computed on the writer thread from the recorded
/// messages (for example Foxglove's scene topics from robot_state), never on the tick thread.
class RecordingTap {
 public:
  virtual ~RecordingTap() = default;
  /// Every recorded message, right after it is written; may write messages of its own.
  virtual void on_message(mcap::Writer& writer, const mcap::MessageView& message) = 0;
};

class Recorder {
 public:
  struct Options {
    std::size_t ring_bytes = 32u << 20;
    mcap::Writer::Options mcap;
  };

  /// Creates the file now (throws mcap::McapError naming the path if it cannot).
  Recorder(const std::string& path, const Options& options);
  ~Recorder();
  Recorder(const Recorder&) = delete;
  Recorder& operator=(const Recorder&) = delete;

  /// Before start(): the file's schemas, channels, attachments and metadata.
  mcap::Writer& writer() { return *writer_; }
  void start();
  /// Before start(): a derived channel (see RecordingTap).
  void add_tap(std::unique_ptr<RecordingTap> tap) { taps_.push_back(std::move(tap)); }

  /// Tick thread: room for one sample of `size` bytes (waits while the ring is full).
  /// Returns null when the recording has failed (see check()). No allocation.
  std::uint8_t* reserve(std::size_t size);
  /// Tick thread: the sample written at reserve()'s pointer is complete.
  void commit(std::uint16_t channel, std::uint64_t log_time_ns, std::size_t size);
  /// Throws mcap::McapError if the recording failed (a write error, a full disk, fail()).
  void check() const;
  /// Tick thread: the recording has failed (the run then stops at check()).
  void fail(const std::string& why);
  /// Drains the ring, writes the summary and closes the file; throws on a write error.
  /// Idempotent.
  void finish();

  const std::string& path() const { return path_; }
  std::uint64_t bytes_written() const { return bytes_written_.load(); }
  std::uint64_t messages() const { return messages_.load(); }
  std::uint64_t ring_waits() const { return ring_waits_.load(); }
  std::size_t ring_capacity() const { return ring_.size(); }
  bool finished() const { return finished_; }

 private:
  struct EntryHeader {
    std::uint32_t size;       // payload bytes; kWrap: the rest of the ring is padding
    std::uint16_t channel;
    std::uint16_t pad;
    std::uint64_t log_time;
  };
  static constexpr std::uint32_t kWrap = 0xffffffffu;
  void writer_loop();

  std::string path_;
  std::unique_ptr<mcap::Writer> writer_;
  std::vector<std::uint8_t> ring_;
  std::atomic<std::uint64_t> head_{0};   // bytes produced (tick thread)
  std::atomic<std::uint64_t> tail_{0};   // bytes consumed (writer thread)
  std::uint64_t reserved_at_ = 0;        // ring position of the reserved entry
  std::vector<std::uint32_t> sequences_;
  std::vector<std::unique_ptr<RecordingTap>> taps_;
  std::thread thread_;
  std::atomic<bool> stopping_{false};
  std::atomic<bool> failed_{false};
  mutable std::mutex error_mutex_;
  std::string error_;
  std::atomic<std::uint64_t> bytes_written_{0}, messages_{0}, ring_waits_{0};
  bool finished_ = false;
};

}  // namespace foothold::runtime
