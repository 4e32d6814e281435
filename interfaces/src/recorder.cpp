#include "foothold/runtime/recorder.hpp"

#include <chrono>
#include <cstring>

namespace foothold::runtime {
namespace {
constexpr std::size_t kHeader = 16;
std::size_t entry_bytes(std::size_t payload) { return (kHeader + payload + 7) & ~std::size_t{7}; }
}  // namespace

Recorder::Recorder(const std::string& path, const Options& options)
    : path_(path), writer_(std::make_unique<mcap::Writer>(path, options.mcap)) {
  static_assert(sizeof(EntryHeader) == kHeader, "ring entry header layout");
  ring_.assign((options.ring_bytes + 7) & ~std::size_t{7}, 0);   // touched now, not mid-run
}

Recorder::~Recorder() {
  try {
    finish();
  } catch (...) {   // finish() is the checked path; a destructor only cleans up
  }
}

void Recorder::start() {
  if (thread_.joinable()) return;
  thread_ = std::thread([this] { writer_loop(); });
}

std::uint8_t* Recorder::reserve(std::size_t size) {
  const std::size_t capacity = ring_.size();
  const std::size_t need = entry_bytes(size);
  if (need > capacity / 2) {
    std::lock_guard<std::mutex> lock(error_mutex_);
    if (!failed_.exchange(true))
      error_ = "recording '" + path_ + "': a sample of " + std::to_string(size) +
               " bytes does not fit the recording ring (" + std::to_string(capacity) + " bytes)";
    return nullptr;
  }
  std::uint64_t head = head_.load(std::memory_order_relaxed);
  std::size_t at = head % capacity;
  // An entry never wraps: pad to the ring's end when it would not fit there.
  const std::size_t padding = capacity - at < need ? capacity - at : 0;
  bool waited = false;
  while (head + padding + need - tail_.load(std::memory_order_acquire) > capacity) {
    if (failed_.load()) return nullptr;
    if (!waited) ring_waits_.fetch_add(1, std::memory_order_relaxed);
    waited = true;
    std::this_thread::sleep_for(std::chrono::microseconds(50));
  }
  if (padding) {
    if (padding >= kHeader) {
      EntryHeader wrap{kWrap, 0, 0, 0};
      std::memcpy(ring_.data() + at, &wrap, kHeader);
    }
    head += padding;
    head_.store(head, std::memory_order_release);
    at = 0;
  }
  reserved_at_ = at;
  // Zeroed: CDR leaves its alignment padding unwritten, and old ring bytes there would make
  // two recordings of the same samples differ.
  std::memset(ring_.data() + at + kHeader, 0, size);
  return ring_.data() + at + kHeader;
}

void Recorder::commit(std::uint16_t channel, std::uint64_t log_time_ns, std::size_t size) {
  EntryHeader header{static_cast<std::uint32_t>(size), channel, 0, log_time_ns};
  std::memcpy(ring_.data() + reserved_at_, &header, kHeader);
  head_.store(head_.load(std::memory_order_relaxed) + entry_bytes(size), std::memory_order_release);
}

void Recorder::writer_loop() {
  const std::size_t capacity = ring_.size();
  try {
    for (;;) {
      // `stopping_` before `head_`: finish() is called after the last commit, so a head read
      // after seeing it holds every sample.
      const bool stopping = stopping_.load(std::memory_order_acquire);
      const std::uint64_t head = head_.load(std::memory_order_acquire);
      std::uint64_t tail = tail_.load(std::memory_order_relaxed);
      if (tail == head) {
        if (stopping) break;
        // Idle: poll rather than be woken, so the tick thread never makes a syscall.
        std::this_thread::sleep_for(std::chrono::microseconds(500));
        continue;
      }
      while (tail != head) {
        const std::size_t at = tail % capacity;
        if (capacity - at < kHeader) {   // padding too short for a wrap marker
          tail += capacity - at;
          continue;
        }
        EntryHeader header;
        std::memcpy(&header, ring_.data() + at, kHeader);
        if (header.size == kWrap) {
          tail += capacity - at;
          continue;
        }
        if (header.channel >= sequences_.size()) sequences_.resize(header.channel + 1u, 0);
        const std::uint32_t sequence = sequences_[header.channel]++;
        writer_->write_message(header.channel, sequence, header.log_time, header.log_time,
                               ring_.data() + at + kHeader, header.size);
        if (!taps_.empty()) {
          mcap::MessageView view;
          view.channel_id = header.channel;
          view.sequence = sequence;
          view.log_time = view.publish_time = header.log_time;
          view.data = ring_.data() + at + kHeader;
          view.size = header.size;
          for (auto& tap : taps_) tap->on_message(*writer_, view);
        }
        tail += entry_bytes(header.size);
        messages_.fetch_add(1, std::memory_order_relaxed);
        // Release the space as soon as the sample is copied into the chunk.
        tail_.store(tail, std::memory_order_release);
      }
      bytes_written_.store(writer_->bytes_written(), std::memory_order_relaxed);
    }
    writer_->close();
    bytes_written_.store(writer_->bytes_written());
  } catch (const std::exception& error) {
    // The file is left without its summary: readers see an incomplete recording, read up
    // to its last complete chunk, rather than a complete-looking file that lost samples.
    writer_->abandon();
    std::lock_guard<std::mutex> lock(error_mutex_);
    if (!failed_.exchange(true)) error_ = error.what();
  }
}

void Recorder::fail(const std::string& why) {
  std::lock_guard<std::mutex> lock(error_mutex_);
  if (!failed_.exchange(true)) error_ = "recording '" + path_ + "': " + why;
}

void Recorder::check() const {
  if (!failed_.load()) return;
  std::lock_guard<std::mutex> lock(error_mutex_);
  throw mcap::McapError(error_);
}

void Recorder::finish() {
  if (finished_) return;
  finished_ = true;
  if (!thread_.joinable()) start();   // a recording of no tick still gets its summary
  stopping_.store(true, std::memory_order_release);
  thread_.join();
  if (failed_.load()) writer_->abandon();   // e.g. a sample that could not be serialized
  check();
}

}  // namespace foothold::runtime
