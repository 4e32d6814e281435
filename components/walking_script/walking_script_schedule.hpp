// The schedule of the walking_script component: "t vx vy wz; t vx vy wz; ..." parsed and
// validated once (configure time), then looked up every tick without allocating.
#pragma once

#include <cstddef>
#include <string>
#include <vector>

namespace foothold::walking_script {

/// One schedule segment: from `start_time` until the next segment's start, walk at this
/// velocity; all zeros means stand.
struct Segment {
  double start_time = 0.0;  ///< s, simulated time
  double forward = 0.0;     ///< m/s
  double lateral = 0.0;     ///< m/s, to the left
  double yaw_rate = 0.0;    ///< rad/s, counter-clockwise
  bool stands() const { return forward == 0.0 && lateral == 0.0 && yaw_rate == 0.0; }
};

/// What the script asks for at a given time.
struct Command {
  double forward = 0.0, lateral = 0.0, yaw_rate = 0.0;
  bool walk = false;
};

class Schedule {
 public:
  /// `segment_at` result when no segment applies (before the first one, or from stop_at on).
  static constexpr std::ptrdiff_t kNone = -1;
  /// Start times and stop_at are compared with this slack (s), so that a tick time a
  /// rounding error short of a start time (tick index x period, in binary) still starts it.
  static constexpr double kTimeTolerance = 1e-9;

  Schedule() = default;
  /// Parses `text` ("t vx vy wz" segments separated by ';', a trailing ';' allowed). Throws
  /// std::invalid_argument "parameter '<parameter>': segment <k> (...): <what is wrong>"
  /// (k counts from 1) for an empty schedule, an empty segment, a non-numeric value, a count
  /// other than 4, a NaN/Inf, a negative start time or start times not increasing.
  /// `stop_at` > 0: from that time on no segment applies (stand); 0: never.
  static Schedule parse(const std::string& text, double stop_at = 0.0,
                        const std::string& parameter = "schedule");

  /// Index of the segment that applies at time `t`, or kNone.
  std::ptrdiff_t segment_at(double t) const;
  /// The command at time `t`: the segment's velocity, walk = false when none applies or
  /// when the segment stands.
  Command command_at(double t) const;

  const std::vector<Segment>& segments() const { return segments_; }
  double stop_at() const { return stop_at_; }

 private:
  std::vector<Segment> segments_;
  double stop_at_ = 0.0;
};

}  // namespace foothold::walking_script
