// Time sources of the executor. The real one reads CLOCK_MONOTONIC and sleeps with
// clock_nanosleep(TIMER_ABSTIME); tests inject a manual clock to check period and overrun
// accounting without depending on wall time.
#pragma once

#include <cstdint>

namespace foothold::runtime {

class Clock {
 public:
  virtual ~Clock() = default;
  virtual std::int64_t now_ns() = 0;
  /// Sleeps until the absolute time `deadline_ns` (returns at once if it has passed).
  virtual void sleep_until(std::int64_t deadline_ns) = 0;
};

class MonotonicClock final : public Clock {
 public:
  std::int64_t now_ns() override;
  void sleep_until(std::int64_t deadline_ns) override;
};

/// A clock that only moves when told to: `sleep_until` jumps to the deadline, `advance`
/// simulates time spent computing.
class ManualClock final : public Clock {
 public:
  std::int64_t now_ns() override { return now_; }
  void sleep_until(std::int64_t deadline_ns) override {
    if (deadline_ns > now_) now_ = deadline_ns;
  }
  void advance(std::int64_t ns) { now_ += ns; }

 private:
  std::int64_t now_ = 0;
};

}  // namespace foothold::runtime
