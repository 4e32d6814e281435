// WalkLog: the per-tick record of a walking run and what is computed from it at the end (the
// summary, a CSV file and the figures 6, 7 and 8 of Ramos et al. 2012). No DDS: the
// walk_recorder component fills it from the walking_status and walking_reference topics.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "foothold/foot.hpp"

namespace foothold::recorder {

using Vec3 = std::array<double, 3>;

using foothold::FootMode;   // foothold/foot.hpp

struct FootSample {
  FootMode mode = FootMode::support;
  std::uint32_t contact_points = 0;
  Vec3 measured{};   ///< foot (ankle) frame position in the world, m
  Vec3 reference{};  ///< the pattern generator's reference position of that frame, m
};

/// One tick of the run.
struct WalkSample {
  double time = 0.0;  ///< s, simulated
  bool walking = false;
  Vec3 com_measured{}, com_reference{};
  FootSample left, right;
  // Counters of the walking task stack, cumulative since its start.
  std::uint64_t steps = 0, one_point_landings = 0, two_point_landings = 0, patch_landings = 0,
                rejected_contacts = 0, stale_references = 0;
  /// Reference ZMP (x, y) from walking_reference; NaN on ticks without a fresh sample.
  double zmp_reference[2] = {std::numeric_limits<double>::quiet_NaN(),
                             std::numeric_limits<double>::quiet_NaN()};
};

/// Error of the measured CoM against its reference in the ground plane (xy), m.
struct TrackingError {
  std::size_t ticks = 0;  ///< ticks it is computed over
  double rms = 0.0;
  double max = 0.0;
};

struct WalkSummary {
  std::size_t ticks = 0;
  double start_time = 0.0, end_time = 0.0;  ///< s, first and last recorded tick
  double duration = 0.0;                    ///< s, end - start + one period
  double planned_duration = 0.0;            ///< s, 0 when not known
  bool ended_early = false;                 ///< the run stopped before the planned duration
  double path_length = 0.0;                 ///< m, measured CoM path in the plane
  double displacement = 0.0;                ///< m, straight line from first to last CoM (xy)
  // Task stack counters at the last tick.
  std::uint64_t steps = 0, one_point_landings = 0, two_point_landings = 0, patch_landings = 0,
                rejected_contacts = 0, stale_references = 0;
  std::size_t walking_ticks = 0;
  TrackingError com_error_walking;  ///< over the ticks where `walking` was true
  TrackingError com_error_all;      ///< over every tick
};

/// The summary as the human-readable text printed and written to <prefix>_summary.txt.
std::string to_text(const WalkSummary& summary);

class WalkLog {
 public:
  /// `period`: s between samples (to tell the run's duration); `planned_duration`: s, the
  /// expected length of the run (0: unknown), to tell whether it ended early.
  explicit WalkLog(double period, double planned_duration = 0.0);

  /// Preallocates for `samples` samples: add() does not allocate within that capacity.
  void reserve(std::size_t samples) { samples_.reserve(samples); }
  /// True when the next add() fits in the preallocated capacity (does not allocate).
  bool has_room() const { return samples_.size() < samples_.capacity(); }
  void add(const WalkSample& sample) { samples_.push_back(sample); }
  void clear() { samples_.clear(); }

  const std::vector<WalkSample>& samples() const { return samples_; }
  double period() const { return period_; }
  double planned_duration() const { return planned_duration_; }

  WalkSummary summary() const;

  // The files. Each throws std::runtime_error naming the path and the errno text when it
  // cannot be written.
  /// One row per sample, a header line with the units.
  void write_csv(const std::string& path) const;
  /// <prefix>_com.png (Fig. 6: CoM in the ground plane), <prefix>_right_foot.png and
  /// <prefix>_left_foot.png (Figs. 7 and 8: foot x, y, z against time). Reference dashed red,
  /// measured solid blue; shaded: the foot is off the ground (swing or landing). Needs at
  /// least one sample (std::logic_error otherwise).
  void write_figures(const std::string& prefix) const;
  /// Throws std::runtime_error naming the folder when the folder of `prefix` (a path
  /// prefix, such as "out/walk") does not exist or is not writable: tells at configure time
  /// what would otherwise fail at the end of a run.
  static void check_output_prefix(const std::string& prefix);

 private:
  std::vector<WalkSample> samples_;
  double period_;
  double planned_duration_;
};

/// Pixel size of <prefix>_right_foot.png and <prefix>_left_foot.png. The CoM figure's size
/// follows the walk (equal scales on x and y): at most kComFigureMaxWidth x kComFigureMaxHeight.
inline constexpr int kFootFigureWidth = 1400, kFootFigureHeight = 1030;
inline constexpr int kComFigureMaxWidth = 1330, kComFigureMaxHeight = 910;

/// Writes `text` to `path`; throws std::runtime_error naming the path and the errno text.
void write_text_file(const std::string& path, const std::string& text);

}  // namespace foothold::recorder
