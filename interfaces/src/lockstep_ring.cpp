#include "foothold/runtime/lockstep_ring.hpp"

#include <fcntl.h>
#include <linux/futex.h>
#include <sched.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <sys/syscall.h>
#include <unistd.h>

#include <cerrno>
#include <climits>
#include <cstring>
#include <new>
#include <stdexcept>

namespace foothold::runtime {
namespace {

constexpr char kMagic[8] = "fhring1";
constexpr std::size_t kLine = 64;   // a cache line: the writer's and the readers' words apart

std::size_t round_up(std::size_t n) { return (n + kLine - 1) / kLine * kLine; }

// A futex shared between processes (no FUTEX_PRIVATE_FLAG): the word lives in shared memory.
void futex_wait(std::atomic<std::uint32_t>& word, std::uint32_t expected,
                std::chrono::nanoseconds timeout) {
  if (timeout.count() <= 0) return;
  timespec relative{static_cast<time_t>(timeout.count() / 1'000'000'000),
                    static_cast<long>(timeout.count() % 1'000'000'000)};
  syscall(SYS_futex, reinterpret_cast<std::uint32_t*>(&word), FUTEX_WAIT, expected, &relative,
          nullptr, 0);
}

void futex_wake(std::atomic<std::uint32_t>& word, int how_many) {
  syscall(SYS_futex, reinterpret_cast<std::uint32_t*>(&word), FUTEX_WAKE, how_many, nullptr,
          nullptr, 0);
}

inline void cpu_relax() {
#if defined(__x86_64__) || defined(__i386__)
  __builtin_ia32_pause();
#elif defined(__aarch64__)
  asm volatile("yield");
#endif
}

}  // namespace

// Counters are 32-bit (a futex word) and compared by unsigned difference, so they may wrap.
struct LockstepRing::Header {
  char magic[8];
  std::uint32_t slot_bytes;
  std::uint32_t slot_stride;
  std::atomic<std::uint32_t> ready;              // set last by create()
  alignas(kLine) std::atomic<std::uint32_t> written;   // samples published: readers' futex
  std::atomic<std::uint32_t> readers_sleeping;
  alignas(kLine) std::atomic<std::uint32_t> reads;     // bumped by every release: writer's futex
  std::atomic<std::uint32_t> writer_sleeping;
  struct Reader {
    alignas(kLine) std::atomic<std::uint32_t> used;
    std::atomic<std::uint32_t> read;   // samples this reader has released
    std::atomic<std::int32_t> pid;
  } readers[kMaxReaders];
};
static_assert(std::atomic<std::uint32_t>::is_always_lock_free, "futex words must be plain words");


LockstepRing::LockstepRing(std::string name, void* memory, std::size_t bytes, int reader)
    : name_(std::move(name)), memory_(memory), bytes_(bytes),
      header_(static_cast<Header*>(memory)), reader_(reader) {}

LockstepRing::~LockstepRing() {
  if (reader_ >= 0) {   // the writer stops waiting for this reader
    header_->readers[reader_].used.store(0);
    header_->reads.fetch_add(1);
    futex_wake(header_->reads, 1);
  } else {
    unlink();
  }
  munmap(memory_, bytes_);
}

std::unique_ptr<LockstepRing> LockstepRing::create(const std::string& name,
                                                   std::size_t slot_bytes) {
  const std::size_t stride = round_up(sizeof(std::uint64_t) + slot_bytes);
  const std::size_t bytes = segment_bytes_for(stride);
  shm_unlink(name.c_str());
  const int fd = shm_open(name.c_str(), O_CREAT | O_EXCL | O_RDWR, 0600);
  if (fd < 0)
    throw std::runtime_error("lockstep link: cannot create shared memory " + name + ": " +
                             std::strerror(errno));
  if (ftruncate(fd, static_cast<off_t>(bytes)) != 0) {
    const int error = errno;
    close(fd);
    shm_unlink(name.c_str());
    throw std::runtime_error("lockstep link: cannot size shared memory " + name + " to " +
                             std::to_string(bytes) + " bytes: " + std::strerror(error));
  }
  void* memory = mmap(nullptr, bytes, PROT_READ | PROT_WRITE, MAP_SHARED, fd, 0);
  close(fd);
  if (memory == MAP_FAILED) {
    shm_unlink(name.c_str());
    throw std::runtime_error("lockstep link: cannot map shared memory " + name + ": " +
                             std::strerror(errno));
  }
  auto* header = new (memory) Header{};   // the pages come zeroed; this only names them
  std::memcpy(header->magic, kMagic, sizeof kMagic);
  header->slot_bytes = static_cast<std::uint32_t>(slot_bytes);
  header->slot_stride = static_cast<std::uint32_t>(stride);
  header->ready.store(1, std::memory_order_release);
  return std::unique_ptr<LockstepRing>(new LockstepRing(name, memory, bytes, -1));
}

std::unique_ptr<LockstepRing> LockstepRing::attach(const std::string& name, std::string* why) {
  const int fd = shm_open(name.c_str(), O_RDWR, 0);
  if (fd < 0) {
    *why = "no shared memory " + name + " (" + std::strerror(errno) + ")";
    return nullptr;
  }
  struct stat info {};
  if (fstat(fd, &info) != 0 || static_cast<std::size_t>(info.st_size) < sizeof(Header)) {
    close(fd);
    *why = "shared memory " + name + " is not sized yet";
    return nullptr;
  }
  const auto bytes = static_cast<std::size_t>(info.st_size);
  void* memory = mmap(nullptr, bytes, PROT_READ | PROT_WRITE, MAP_SHARED, fd, 0);
  close(fd);
  if (memory == MAP_FAILED) {
    *why = "cannot map shared memory " + name + ": " + std::strerror(errno);
    return nullptr;
  }
  auto* header = static_cast<Header*>(memory);
  if (std::memcmp(header->magic, kMagic, sizeof kMagic) != 0 ||
      header->ready.load(std::memory_order_acquire) != 1 ||
      segment_bytes_for(header->slot_stride) != bytes) {
    munmap(memory, bytes);
    *why = "shared memory " + name + " is not a foothold lockstep ring of this version";
    return nullptr;
  }
  for (int i = 0; i < kMaxReaders; ++i) {
    std::uint32_t unused = 0;
    auto& place = header->readers[i];
    if (!place.used.compare_exchange_strong(unused, 1)) continue;
    place.read.store(header->written.load());   // from now on: the writer waits for us
    place.pid.store(static_cast<std::int32_t>(getpid()));
    header->reads.fetch_add(1);   // a writer that saw the place taken with a stale count
    futex_wake(header->reads, 1);
    return std::unique_ptr<LockstepRing>(new LockstepRing(name, memory, bytes, i));
  }
  munmap(memory, bytes);
  *why = "shared memory " + name + " has " + std::to_string(kMaxReaders) + " readers already";
  return nullptr;
}

void LockstepRing::unlink() {
  if (unlinked_ || reader_ >= 0) return;
  shm_unlink(name_.c_str());
  unlinked_ = true;
}

int LockstepRing::attached_readers() const {
  int count = 0;
  for (const auto& place : header_->readers) count += place.used.load() ? 1 : 0;
  return count;
}

std::string LockstepRing::reader_pids() const {
  std::string pids;
  for (const auto& place : header_->readers)
    if (place.used.load()) pids += (pids.empty() ? "" : ", ") + std::to_string(place.pid.load());
  return pids.empty() ? "none" : pids;
}

std::size_t LockstepRing::segment_bytes_for(std::size_t stride) {
  return round_up(sizeof(Header)) + stride * kSlots;
}

std::uint8_t* LockstepRing::slot(std::uint32_t index) const {
  return static_cast<std::uint8_t*>(memory_) + round_up(sizeof(Header)) +
         static_cast<std::size_t>(index % kSlots) * header_->slot_stride;
}

std::uint8_t* LockstepRing::next_slot(std::size_t* capacity) {
  const std::uint32_t written = header_->written.load(std::memory_order_relaxed);
  for (const auto& place : header_->readers)
    if (place.used.load(std::memory_order_acquire) &&
        written - place.read.load(std::memory_order_acquire) >= kSlots)
      return nullptr;
  *capacity = header_->slot_bytes;
  return slot(written) + sizeof(std::uint64_t);
}

void LockstepRing::publish(std::size_t length) {
  const std::uint32_t written = header_->written.load(std::memory_order_relaxed);
  const std::uint64_t bytes = length;
  std::memcpy(slot(written), &bytes, sizeof bytes);
  // seq_cst store, then the sleepers' count: a reader that counted itself before this store
  // is woken; one that counts itself after sees the new value before it sleeps.
  header_->written.store(written + 1);
  if (header_->readers_sleeping.load() > 0) futex_wake(header_->written, INT_MAX);
}

bool LockstepRing::wait_for_space(std::chrono::nanoseconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  std::size_t capacity = 0;
  while (!next_slot(&capacity)) {
    const auto left = deadline - std::chrono::steady_clock::now();
    if (left.count() <= 0) return false;
    header_->writer_sleeping.fetch_add(1);
    const std::uint32_t seen = header_->reads.load();
    if (!next_slot(&capacity)) futex_wait(header_->reads, seen, left);
    header_->writer_sleeping.fetch_sub(1);
  }
  return true;
}

const std::uint8_t* LockstepRing::peek(std::size_t* length) const {
  const std::uint32_t read = header_->readers[reader_].read.load(std::memory_order_relaxed);
  if (header_->written.load(std::memory_order_acquire) == read) return nullptr;
  std::uint64_t bytes = 0;
  std::memcpy(&bytes, slot(read), sizeof bytes);
  *length = static_cast<std::size_t>(bytes);
  return slot(read) + sizeof(std::uint64_t);
}

void LockstepRing::release() {
  auto& place = header_->readers[reader_];
  place.read.store(place.read.load(std::memory_order_relaxed) + 1, std::memory_order_release);
  header_->reads.fetch_add(1);
  if (header_->writer_sleeping.load() > 0) futex_wake(header_->reads, 1);
}

bool LockstepRing::wait_for_sample(std::chrono::nanoseconds spin,
                                   std::chrono::nanoseconds timeout) {
  const auto start = std::chrono::steady_clock::now();
  const auto& place = header_->readers[reader_];
  auto unread = [&] {
    return header_->written.load(std::memory_order_acquire) !=
           place.read.load(std::memory_order_relaxed);
  };
  // Spinning first: the peer usually answers within a tick, and a futex wake-up costs a
  // system call on both sides plus the scheduler's latency.
  for (unsigned n = 0; !unread(); ++n) {
    if ((n & 63) == 0 && std::chrono::steady_clock::now() - start >= spin) break;
    sched_yield();
  }
  while (!unread()) {
    const auto left = timeout - (std::chrono::steady_clock::now() - start);
    if (left.count() <= 0) return false;
    header_->readers_sleeping.fetch_add(1);
    const std::uint32_t seen = header_->written.load();
    if (seen == place.read.load(std::memory_order_relaxed))
      futex_wait(header_->written, seen, std::chrono::duration_cast<std::chrono::nanoseconds>(left));
    header_->readers_sleeping.fetch_sub(1);
  }
  return true;
}

}  // namespace foothold::runtime
