#include "foothold/recorder/walk_log.hpp"

#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdarg>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <stdexcept>
#include <utility>

#include "foothold/recorder/png_canvas.hpp"

namespace foothold::recorder {

namespace {

using png::Axes;
using png::Canvas;
using png::Stroke;
using XY = std::pair<double, double>;

// The colours of every figure, explained in its legend.
constexpr png::Rgb kMeasuredColour = png::kBlue, kReferenceColour = png::kRed,
                   kLeftColour = png::kGreen, kRightColour = png::kMagenta;

void appendf(std::string& text, const char* format, ...) __attribute__((format(printf, 2, 3)));
void appendf(std::string& text, const char* format, ...) {
  char buffer[512];
  va_list args;
  va_start(args, format);
  std::vsnprintf(buffer, sizeof buffer, format, args);
  va_end(args);
  text += buffer;
}

void append_error(std::string& text, const char* label, const TrackingError& e) {
  if (e.ticks == 0)
    appendf(text, "  CoM error, %-8s no tick with a reference\n", label);
  else
    appendf(text, "  CoM error, %-8s RMS %.4f m, max %.4f m in the plane over %zu ticks\n", label,
            e.rms, e.max, e.ticks);
}

double plane_distance(const Vec3& a, const Vec3& b) { return std::hypot(a[0] - b[0], a[1] - b[1]); }

void accumulate(TrackingError& e, double error, double& sum_of_squares) {
  ++e.ticks;
  sum_of_squares += error * error;
  e.max = std::max(e.max, error);
}

void finish(TrackingError& e, double sum_of_squares) {
  e.rms = e.ticks ? std::sqrt(sum_of_squares / static_cast<double>(e.ticks)) : 0.0;
}

// The span of the finite values seen, widened to at least `min_span` and padded by `pad`
// of itself on each side, so that a flat curve still gets a readable axis.
struct Span {
  double lo = std::numeric_limits<double>::infinity();
  double hi = -std::numeric_limits<double>::infinity();
  void include(double v) {
    if (!std::isfinite(v)) return;
    lo = std::min(lo, v);
    hi = std::max(hi, v);
  }
  Span padded(double min_span, double pad) const {
    Span s = *this;
    if (!(s.lo <= s.hi)) s.lo = s.hi = 0.0;  // nothing finite seen
    const double centre = 0.5 * (s.lo + s.hi);
    const double half = 0.5 * std::max(s.hi - s.lo, min_span) * (1.0 + 2.0 * pad);
    return Span{centre - half, centre + half};
  }
  double width() const { return hi - lo; }
};

// Fig. 6: the CoM in the ground plane, equal scales on both axes.
void plot_com_plane(const std::vector<WalkSample>& samples, const std::string& path) {
  Span xs, ys;
  for (const WalkSample& s : samples)
    for (const Vec3* p : {&s.com_measured, &s.com_reference, &s.left.measured, &s.right.measured}) {
      xs.include((*p)[0]);
      ys.include((*p)[1]);
    }
  Span x_span = xs.padded(0.2, 0.08), y_span = ys.padded(0.2, 0.08);
  // Equal scales: the longer side gets the full size, the shorter one at least 320 pixels
  // (its data range widened to match).
  constexpr int kMaxWidth = 1200, kMaxHeight = 760, kMinSide = 320;
  const double scale = std::min(kMaxWidth / x_span.width(), kMaxHeight / y_span.width());
  const int plot_w = std::max(kMinSide, static_cast<int>(std::lround(x_span.width() * scale)));
  const int plot_h = std::max(kMinSide, static_cast<int>(std::lround(y_span.width() * scale)));
  const auto widen = [scale](Span s, int pixels) {
    const double centre = 0.5 * (s.lo + s.hi), half = 0.5 * pixels / scale;
    return Span{centre - half, centre + half};
  };
  x_span = widen(x_span, plot_w);
  y_span = widen(y_span, plot_h);

  Canvas canvas(plot_w + 130, plot_h + 150);
  static_assert(kMaxWidth + 130 == kComFigureMaxWidth && kMaxHeight + 150 == kComFigureMaxHeight);
  const Axes axes{canvas, 100, 90, plot_w, plot_h, x_span.lo, x_span.hi, y_span.lo, y_span.hi};
  axes.frame("X (M)", "Y (M)");
  canvas.text(100, 12, "COM IN THE GROUND PLANE", 3, png::kBlack);
  canvas.legend(100, 36, "REFERENCE", kReferenceColour, Stroke::dashed);
  canvas.legend(270, 36, "MEASURED", kMeasuredColour, Stroke::solid);
  canvas.fill_rect(113, 56, 123, 66, kLeftColour);
  canvas.text(144, 56, "LEFT FOOT", 2, png::kBlack);
  canvas.fill_rect(283, 56, 293, 66, kRightColour);
  canvas.text(314, 56, "RIGHT FOOT", 2, png::kBlack);

  // Footprints: where each foot stands at the start and every time it reaches support.
  for (std::size_t i = 0; i < samples.size(); ++i)
    for (const bool left : {true, false}) {
      const FootSample& foot = left ? samples[i].left : samples[i].right;
      const bool landed = foot.mode == FootMode::support &&
                          (i == 0 || (left ? samples[i - 1].left : samples[i - 1].right).mode !=
                                         FootMode::support);
      if (!landed) continue;
      const int x = static_cast<int>(axes.px(foot.measured[0]));
      const int y = static_cast<int>(axes.py(foot.measured[1]));
      canvas.fill_rect(x - 4, y - 4, x + 4, y + 4, left ? kLeftColour : kRightColour);
    }
  const std::size_t n = samples.size();
  axes.polyline(n, [&](std::size_t i) { return XY{samples[i].com_measured[0], samples[i].com_measured[1]}; },
                kMeasuredColour, 2, Stroke::solid);
  axes.polyline(n, [&](std::size_t i) { return XY{samples[i].com_reference[0], samples[i].com_reference[1]}; },
                kReferenceColour, 2, Stroke::dashed);
  canvas.write_png(path);
}

// Figs. 7 and 8: one foot's x, y and z against time, three stacked panels.
void plot_foot(const std::vector<WalkSample>& samples, bool left, const std::string& path) {
  const auto foot = [left](const WalkSample& s) -> const FootSample& { return left ? s.left : s.right; };
  const double t0 = samples.front().time;
  const double t1 = std::max(samples.back().time, t0 + 1e-3);
  constexpr int kLeft = 110, kWidth = 1250, kPanelHeight = 240, kPanelGap = 80, kTop = 90;
  Canvas canvas(kFootFigureWidth, kFootFigureHeight);
  static_assert(kLeft + kWidth + 40 == kFootFigureWidth &&
                kTop + 3 * kPanelHeight + 2 * kPanelGap + 60 == kFootFigureHeight);
  canvas.text(kLeft, 12, left ? "LEFT FOOT" : "RIGHT FOOT", 3, png::kBlack);
  canvas.fill_rect(kLeft, 40, kLeft + 36, 50, png::kShade);
  canvas.text(kLeft + 44, 40, "OFF THE GROUND", 2, png::kBlack);
  static const char* const kAxisLabels[3] = {"X (M)", "Y (M)", "Z (M)"};
  for (int k = 0; k < 3; ++k) {
    Span values;
    for (const WalkSample& s : samples) {
      values.include(foot(s).measured[static_cast<std::size_t>(k)]);
      values.include(foot(s).reference[static_cast<std::size_t>(k)]);
    }
    const Span v = values.padded(0.01, 0.05);
    const int top = kTop + k * (kPanelHeight + kPanelGap);
    const Axes axes{canvas, kLeft, top, kWidth, kPanelHeight, t0, t1, v.lo, v.hi};
    // Shade from each off-the-ground tick to the next one (several ticks may share a column).
    int shaded_until = -1;
    for (std::size_t i = 0; i < samples.size(); ++i) {
      if (foot(samples[i]).mode == FootMode::support) continue;
      const int from = std::max(shaded_until + 1, static_cast<int>(axes.px(samples[i].time)));
      const double next_time = i + 1 < samples.size() ? samples[i + 1].time : samples[i].time;
      const int to = static_cast<int>(axes.px(next_time));
      if (to < from) continue;
      canvas.fill_rect(from, top + 1, to, top + kPanelHeight - 1, png::kShade);
      shaded_until = to;
    }
    axes.frame(k == 2 ? "T (S)" : "", kAxisLabels[k]);
    const auto coordinate = [&](const Vec3& p, std::size_t i) {
      return XY{samples[i].time, p[static_cast<std::size_t>(k)]};
    };
    axes.polyline(samples.size(), [&](std::size_t i) { return coordinate(foot(samples[i]).measured, i); },
                  kMeasuredColour, 2, Stroke::solid);
    axes.polyline(samples.size(), [&](std::size_t i) { return coordinate(foot(samples[i]).reference, i); },
                  kReferenceColour, 2, Stroke::dashed);
  }
  canvas.legend(kLeft + 260, 40, "REFERENCE", kReferenceColour, Stroke::dashed);
  canvas.legend(kLeft + 490, 40, "MEASURED", kMeasuredColour, Stroke::solid);
  canvas.write_png(path);
}

}  // namespace

WalkLog::WalkLog(double period, double planned_duration)
    : period_(period), planned_duration_(planned_duration) {
  if (!(period > 0.0) || !std::isfinite(period))
    throw std::invalid_argument("WalkLog: the period must be > 0 s");
  if (!(planned_duration >= 0.0) || !std::isfinite(planned_duration))
    throw std::invalid_argument("WalkLog: the planned duration must be >= 0 s (0: unknown)");
}

WalkSummary WalkLog::summary() const {
  WalkSummary out;
  out.planned_duration = planned_duration_;
  out.ticks = samples_.size();
  if (samples_.empty()) return out;
  const WalkSample& first = samples_.front();
  const WalkSample& last = samples_.back();
  out.start_time = first.time;
  out.end_time = last.time;
  out.duration = last.time - first.time + period_;
  // A run of D seconds has its last tick at D - period; half a period of slack for rounding.
  out.ended_early = planned_duration_ > 0.0 && last.time + period_ < planned_duration_ - 0.5 * period_;
  out.displacement = plane_distance(last.com_measured, first.com_measured);
  out.steps = last.steps;
  out.one_point_landings = last.one_point_landings;
  out.two_point_landings = last.two_point_landings;
  out.patch_landings = last.patch_landings;
  out.rejected_contacts = last.rejected_contacts;
  out.stale_references = last.stale_references;
  double walking_squares = 0.0, all_squares = 0.0;
  for (std::size_t i = 0; i < samples_.size(); ++i) {
    const WalkSample& s = samples_[i];
    if (i > 0) out.path_length += plane_distance(s.com_measured, samples_[i - 1].com_measured);
    if (s.walking) ++out.walking_ticks;
    const double error = plane_distance(s.com_measured, s.com_reference);
    if (!std::isfinite(error)) continue;  // no reference yet: nothing to compare
    accumulate(out.com_error_all, error, all_squares);
    if (s.walking) accumulate(out.com_error_walking, error, walking_squares);
  }
  finish(out.com_error_all, all_squares);
  finish(out.com_error_walking, walking_squares);
  return out;
}

std::string to_text(const WalkSummary& s) {
  using ull = unsigned long long;
  std::string text = "walk summary\n";
  if (s.ticks == 0) return text + "  no sample recorded\n";
  appendf(text, "  duration            %.3f s (%zu ticks, t = %.3f .. %.3f s)\n", s.duration,
          s.ticks, s.start_time, s.end_time);
  if (s.planned_duration <= 0.0)
    appendf(text, "  planned duration    unknown (duration_hint = 0): cannot tell an early end\n");
  else if (s.ended_early)
    appendf(text, "  ENDED EARLY         ended at t = %.3f s of planned %.3f s (a fall verdict, an "
            "error or a stop: see the run's report)\n", s.end_time, s.planned_duration);
  else
    appendf(text, "  planned duration    %.3f s: ran to the end\n", s.planned_duration);
  appendf(text, "  distance walked     CoM path %.3f m in the ground plane, straight-line "
          "displacement %.3f m\n", s.path_length, s.displacement);
  appendf(text, "  steps               %llu\n", static_cast<ull>(s.steps));
  appendf(text, "  landings            %llu one-point, %llu two-point, %llu patch (first contact)\n",
          static_cast<ull>(s.one_point_landings), static_cast<ull>(s.two_point_landings),
          static_cast<ull>(s.patch_landings));
  appendf(text, "  rejected contacts   %llu\n", static_cast<ull>(s.rejected_contacts));
  appendf(text, "  stale references    %llu ticks without a fresh walking reference\n",
          static_cast<ull>(s.stale_references));
  appendf(text, "  walking             %zu of %zu ticks\n", s.walking_ticks, s.ticks);
  append_error(text, "walking", s.com_error_walking);
  append_error(text, "all", s.com_error_all);
  return text;
}

void write_text_file(const std::string& path, const std::string& text) {
  png::write_file(path, text.data(), text.size());
}

void WalkLog::write_csv(const std::string& path) const {
  std::string text =
      "t_s,com_x_m,com_y_m,com_z_m,com_ref_x_m,com_ref_y_m,com_ref_z_m,"
      "left_x_m,left_y_m,left_z_m,left_ref_x_m,left_ref_y_m,left_ref_z_m,"
      "right_x_m,right_y_m,right_z_m,right_ref_x_m,right_ref_y_m,right_ref_z_m,"
      "left_mode,right_mode,left_contact_points,right_contact_points,steps,walking,"
      "one_point_landings,two_point_landings,patch_landings,rejected_contacts,stale_references,"
      "zmp_ref_x_m,zmp_ref_y_m\n";
  text.reserve(text.size() + samples_.size() * 400);
  char row[1024];
  for (const WalkSample& s : samples_) {
    const Vec3* v[6] = {&s.com_measured, &s.com_reference, &s.left.measured, &s.left.reference,
                        &s.right.measured, &s.right.reference};
    int n = std::snprintf(row, sizeof row, "%.6f", s.time);
    for (const Vec3* p : v)
      n += std::snprintf(row + n, sizeof row - static_cast<std::size_t>(n), ",%.9g,%.9g,%.9g",
                         (*p)[0], (*p)[1], (*p)[2]);
    std::snprintf(row + n, sizeof row - static_cast<std::size_t>(n),
                  ",%s,%s,%u,%u,%llu,%d,%llu,%llu,%llu,%llu,%llu,%.9g,%.9g\n", to_string(s.left.mode),
                  to_string(s.right.mode), static_cast<unsigned>(s.left.contact_points),
                  static_cast<unsigned>(s.right.contact_points),
                  static_cast<unsigned long long>(s.steps), s.walking ? 1 : 0,
                  static_cast<unsigned long long>(s.one_point_landings),
                  static_cast<unsigned long long>(s.two_point_landings),
                  static_cast<unsigned long long>(s.patch_landings),
                  static_cast<unsigned long long>(s.rejected_contacts),
                  static_cast<unsigned long long>(s.stale_references), s.zmp_reference[0],
                  s.zmp_reference[1]);
    text += row;
  }
  write_text_file(path, text);
}

void WalkLog::write_figures(const std::string& prefix) const {
  if (samples_.empty()) throw std::logic_error("WalkLog::write_figures: no sample to plot");
  plot_com_plane(samples_, prefix + "_com.png");
  plot_foot(samples_, false, prefix + "_right_foot.png");
  plot_foot(samples_, true, prefix + "_left_foot.png");
}

void WalkLog::check_output_prefix(const std::string& prefix) {
  if (prefix.empty() || prefix.back() == '/')
    throw std::runtime_error("output prefix '" + prefix +
                             "' names no file; expected a path prefix such as 'results/walk'");
  const std::size_t slash = prefix.rfind('/');
  const std::string folder = slash == std::string::npos ? "." : slash == 0 ? "/" : prefix.substr(0, slash);
  struct stat info {};
  if (::stat(folder.c_str(), &info) != 0)
    throw std::runtime_error("output folder '" + folder + "' (of '" + prefix +
                             "'): " + std::strerror(errno));
  if (!S_ISDIR(info.st_mode))
    throw std::runtime_error("output folder '" + folder + "' (of '" + prefix + "') is not a folder");
  if (::access(folder.c_str(), W_OK) != 0)
    throw std::runtime_error("output folder '" + folder + "' (of '" + prefix +
                             "'): " + std::strerror(errno));
}

}  // namespace foothold::recorder
