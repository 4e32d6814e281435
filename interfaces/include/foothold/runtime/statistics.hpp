// Fixed-size statistics of update times: no allocation when recording.
#pragma once

#include <array>
#include <cmath>
#include <cstdint>

namespace foothold::runtime {

/// Log-spaced histogram of durations from 10 ns to 10 s, 24 bins per decade (10 % wide).
class DurationHistogram {
 public:
  static constexpr int kBinsPerDecade = 24;
  static constexpr int kBins = 9 * kBinsPerDecade;   // 1e1 .. 1e10 ns

  void add(std::int64_t ns) {
    ++count_;
    if (ns > max_ns_) max_ns_ = ns;
    const double value = ns < 10 ? 10.0 : static_cast<double>(ns);
    int bin = static_cast<int>((std::log10(value) - 1.0) * kBinsPerDecade);
    if (bin >= kBins) bin = kBins - 1;
    ++bins_[static_cast<std::size_t>(bin)];
  }

  /// The q-quantile (0 < q < 1) in seconds: the geometric centre of the bin that holds it,
  /// clamped to the observed maximum. 0 when empty.
  double quantile(double q) const {
    if (count_ == 0) return 0.0;
    const auto rank = static_cast<std::uint64_t>(std::ceil(q * static_cast<double>(count_)));
    std::uint64_t seen = 0;
    for (int bin = 0; bin < kBins; ++bin) {
      seen += bins_[static_cast<std::size_t>(bin)];
      if (seen >= rank && seen > 0) {
        const double centre_ns = std::pow(10.0, 1.0 + (bin + 0.5) / kBinsPerDecade);
        return std::fmin(centre_ns, static_cast<double>(max_ns_)) * 1e-9;
      }
    }
    return static_cast<double>(max_ns_) * 1e-9;
  }

  double max() const { return static_cast<double>(max_ns_) * 1e-9; }
  std::uint64_t count() const { return count_; }
  void clear() { *this = DurationHistogram(); }

 private:
  std::array<std::uint64_t, kBins> bins_{};
  std::uint64_t count_ = 0;
  std::int64_t max_ns_ = 0;
};

}  // namespace foothold::runtime
