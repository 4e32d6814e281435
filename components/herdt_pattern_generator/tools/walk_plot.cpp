// foothold_walk_plot: runs the pattern generator core for a straight-then-turn walk and
// writes two PNG images (no plotting library: a tiny rasteriser and an uncompressed PNG
// writer, zlib stored blocks + CRC-32 + Adler-32).
//
//   foothold_walk_plot [output_prefix]     (default "walk": walk_plane.png, walk_time.png)
//
// walk_plane.png: the ground plane like Fig. 6 of Ramos et al.: the soles of the landed
//   footsteps (left green, right magenta, with the ZMP box inside), the CoM path (blue) and
//   the ZMP reference (red).
// walk_time.png: x (top) and y (bottom) against time: CoM (blue), ZMP (red), left foot
//   (green), right foot (magenta).
// The walk: standing 0.5 s, 0.2 m/s for 8 s, then 0.2 m/s and 0.2 rad/s for 6 s, then stop.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <string>
#include <vector>

#include "foothold/walking/pattern_generator.hpp"

namespace {

using foothold::walking::Box2d;
using foothold::walking::Foot;
using foothold::walking::FootPose;
using foothold::walking::HerdtPatternGenerator;
using foothold::walking::PatternGeneratorParameters;
using foothold::walking::SupportPhase;
using foothold::walking::VelocityCommand;
using foothold::walking::WalkingSample;

struct Rgb {
  std::uint8_t r, g, b;
};
constexpr Rgb kBlack{0, 0, 0}, kGrey{170, 170, 170}, kLight{225, 225, 225}, kBlue{20, 60, 220},
    kRed{220, 30, 30}, kGreen{20, 150, 40}, kMagenta{190, 30, 190};

// ---- PNG -------------------------------------------------------------------------------
std::uint32_t crc32(const std::uint8_t* data, std::size_t size, std::uint32_t crc = 0) {
  crc = ~crc;
  for (std::size_t i = 0; i < size; ++i) {
    crc ^= data[i];
    for (int k = 0; k < 8; ++k) crc = (crc >> 1) ^ (0xEDB88320u & (0u - (crc & 1u)));
  }
  return ~crc;
}

void put_u32(std::vector<std::uint8_t>& out, std::uint32_t v) {
  for (int shift = 24; shift >= 0; shift -= 8) out.push_back(static_cast<std::uint8_t>(v >> shift));
}

void write_chunk(std::ofstream& file, const char* type, const std::vector<std::uint8_t>& data) {
  std::vector<std::uint8_t> chunk;
  put_u32(chunk, static_cast<std::uint32_t>(data.size()));
  chunk.insert(chunk.end(), type, type + 4);
  chunk.insert(chunk.end(), data.begin(), data.end());
  put_u32(chunk, crc32(chunk.data() + 4, chunk.size() - 4));
  file.write(reinterpret_cast<const char*>(chunk.data()), static_cast<std::streamsize>(chunk.size()));
}

class Canvas {
 public:
  Canvas(int width, int height) : width_(width), height_(height), pixels_(3u * width * height, 255) {}
  int width() const { return width_; }
  int height() const { return height_; }

  void set(int x, int y, Rgb c) {
    if (x < 0 || y < 0 || x >= width_ || y >= height_) return;
    std::uint8_t* p = &pixels_[3u * (static_cast<std::size_t>(y) * width_ + x)];
    p[0] = c.r;
    p[1] = c.g;
    p[2] = c.b;
  }
  void dot(double x, double y, int radius, Rgb c) {
    for (int dy = -radius; dy <= radius; ++dy)
      for (int dx = -radius; dx <= radius; ++dx)
        if (dx * dx + dy * dy <= radius * radius)
          set(static_cast<int>(std::lround(x)) + dx, static_cast<int>(std::lround(y)) + dy, c);
  }
  void line(double x0, double y0, double x1, double y1, Rgb c, int thickness = 1) {
    const int steps = static_cast<int>(std::max(std::abs(x1 - x0), std::abs(y1 - y0))) + 1;
    for (int i = 0; i <= steps; ++i) {
      const double s = static_cast<double>(i) / steps;
      dot(x0 + s * (x1 - x0), y0 + s * (y1 - y0), thickness / 2, c);
    }
  }
  // 3 x 5 glyphs, scaled.
  void text(int x, int y, const std::string& s, int scale, Rgb c) {
    for (char ch : s) {
      const char* const* glyph = find_glyph(ch);
      if (glyph)
        for (int row = 0; row < 5; ++row)
          for (int col = 0; col < 3; ++col)
            if (glyph[row][col] == '#')
              for (int a = 0; a < scale; ++a)
                for (int b = 0; b < scale; ++b) set(x + col * scale + a, y + row * scale + b, c);
      x += 4 * scale;
    }
  }

  bool write_png(const std::string& path) const {
    std::ofstream file(path, std::ios::binary);
    if (!file) return false;
    static const std::uint8_t signature[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1A, '\n'};
    file.write(reinterpret_cast<const char*>(signature), 8);
    std::vector<std::uint8_t> header;
    put_u32(header, static_cast<std::uint32_t>(width_));
    put_u32(header, static_cast<std::uint32_t>(height_));
    header.insert(header.end(), {8, 2, 0, 0, 0});  // 8 bits, RGB, deflate, no filter, no interlace
    write_chunk(file, "IHDR", header);
    // Raw scanlines (filter byte 0), wrapped in zlib with stored (uncompressed) blocks.
    std::vector<std::uint8_t> raw;
    for (int y = 0; y < height_; ++y) {
      raw.push_back(0);
      raw.insert(raw.end(), pixels_.begin() + 3 * y * width_, pixels_.begin() + 3 * (y + 1) * width_);
    }
    std::vector<std::uint8_t> z = {0x78, 0x01};
    for (std::size_t at = 0; at < raw.size() || at == 0;) {
      const std::size_t n = std::min<std::size_t>(65535, raw.size() - at);
      const bool last = at + n == raw.size();
      z.push_back(last ? 1 : 0);
      z.push_back(static_cast<std::uint8_t>(n & 0xFF));
      z.push_back(static_cast<std::uint8_t>(n >> 8));
      z.push_back(static_cast<std::uint8_t>(~n & 0xFF));
      z.push_back(static_cast<std::uint8_t>((~n >> 8) & 0xFF));
      z.insert(z.end(), raw.begin() + static_cast<std::ptrdiff_t>(at),
               raw.begin() + static_cast<std::ptrdiff_t>(at + n));
      at += n;
      if (last) break;
    }
    std::uint32_t a = 1, b = 0;  // Adler-32
    for (std::uint8_t v : raw) {
      a = (a + v) % 65521;
      b = (b + a) % 65521;
    }
    put_u32(z, (b << 16) | a);
    write_chunk(file, "IDAT", z);
    write_chunk(file, "IEND", {});
    return static_cast<bool>(file);
  }

 private:
  static const char* const* find_glyph(char ch) {
    static const char* const glyphs[][6] = {
        {"0", "###", "#.#", "#.#", "#.#", "###"}, {"1", ".#.", "##.", ".#.", ".#.", "###"},
        {"2", "###", "..#", "###", "#..", "###"}, {"3", "###", "..#", "###", "..#", "###"},
        {"4", "#.#", "#.#", "###", "..#", "..#"}, {"5", "###", "#..", "###", "..#", "###"},
        {"6", "###", "#..", "###", "#.#", "###"}, {"7", "###", "..#", "..#", "..#", "..#"},
        {"8", "###", "#.#", "###", "#.#", "###"}, {"9", "###", "#.#", "###", "..#", "###"},
        {"-", "...", "...", "###", "...", "..."}, {".", "...", "...", "...", "...", ".#."},
        {"C", "###", "#..", "#..", "#..", "###"}, {"O", "###", "#.#", "#.#", "#.#", "###"},
        {"M", "#.#", "###", "###", "#.#", "#.#"}, {"Z", "###", "..#", ".#.", "#..", "###"},
        {"P", "###", "#.#", "###", "#..", "#.."}, {"F", "###", "#..", "###", "#..", "#.."},
        {"E", "###", "#..", "###", "#..", "###"}, {"T", "###", ".#.", ".#.", ".#.", ".#."},
        {"X", "#.#", "#.#", ".#.", "#.#", "#.#"}, {"Y", "#.#", "#.#", ".#.", ".#.", ".#."},
        {"S", "###", "#..", "###", "..#", "###"}, {"L", "#..", "#..", "#..", "#..", "###"},
        {"R", "###", "#.#", "##.", "#.#", "#.#"}};
    for (const auto& g : glyphs)
      if (g[0][0] == ch) return g + 1;
    return nullptr;
  }

  int width_, height_;
  std::vector<std::uint8_t> pixels_;
};

// ---- axes ------------------------------------------------------------------------------
double nice_step(double span) {
  const double raw = span / 6.0, magnitude = std::pow(10.0, std::floor(std::log10(raw)));
  for (double m : {1.0, 2.0, 5.0, 10.0})
    if (m * magnitude >= raw) return m * magnitude;
  return 10 * magnitude;
}

std::string format_tick(double v, double step) {
  char buffer[32];
  const int decimals = step >= 1 ? 0 : static_cast<int>(std::ceil(-std::log10(step) - 1e-9));
  std::snprintf(buffer, sizeof buffer, "%.*f", decimals, std::abs(v) < 1e-12 ? 0.0 : v);
  return buffer;
}

// A plot area in a canvas mapping data (x, y) to pixels.
struct Axes {
  Canvas& canvas;
  int left, top, width, height;
  double x_min, x_max, y_min, y_max;

  double px(double x) const { return left + (x - x_min) / (x_max - x_min) * width; }
  double py(double y) const { return top + height - (y - y_min) / (y_max - y_min) * height; }
  void line(double x0, double y0, double x1, double y1, Rgb c, int thickness = 1) const {
    canvas.line(px(x0), py(y0), px(x1), py(y1), c, thickness);
  }
  void polyline(const std::vector<double>& xs, const std::vector<double>& ys, Rgb c,
                int thickness = 2) const {
    for (std::size_t i = 1; i < xs.size(); ++i) line(xs[i - 1], ys[i - 1], xs[i], ys[i], c, thickness);
  }
  void frame(const std::string& x_label, const std::string& y_label) const {
    const double xs = nice_step(x_max - x_min), ys = nice_step(y_max - y_min);
    for (double x = std::ceil(x_min / xs) * xs; x <= x_max + 1e-9; x += xs) {
      canvas.line(px(x), top, px(x), top + height, kLight);
      canvas.text(static_cast<int>(px(x)) - 8, top + height + 6, format_tick(x, xs), 2, kBlack);
    }
    for (double y = std::ceil(y_min / ys) * ys; y <= y_max + 1e-9; y += ys) {
      canvas.line(left, py(y), left + width, py(y), kLight);
      canvas.text(left - 52, static_cast<int>(py(y)) - 5, format_tick(y, ys), 2, kBlack);
    }
    canvas.line(left, top, left + width, top, kBlack);
    canvas.line(left, top + height, left + width, top + height, kBlack);
    canvas.line(left, top, left, top + height, kBlack);
    canvas.line(left + width, top, left + width, top + height, kBlack);
    canvas.text(left + width / 2 - 10, top + height + 24, x_label, 3, kBlack);
    canvas.text(left - 56, top - 22, y_label, 3, kBlack);
  }
};

void draw_box(const Axes& axes, const FootPose& pose, const Box2d& box, Rgb c, int thickness) {
  const double cs = std::cos(pose.yaw), sn = std::sin(pose.yaw);
  const std::array<std::array<double, 2>, 4> corners = {
      {{box.x_min, box.y_min}, {box.x_max, box.y_min}, {box.x_max, box.y_max}, {box.x_min, box.y_max}}};
  for (int i = 0; i < 4; ++i) {
    const auto& a = corners[static_cast<std::size_t>(i)];
    const auto& b = corners[static_cast<std::size_t>((i + 1) % 4)];
    axes.line(pose.position.x() + cs * a[0] - sn * a[1], pose.position.y() + sn * a[0] + cs * a[1],
              pose.position.x() + cs * b[0] - sn * b[1], pose.position.y() + sn * b[0] + cs * b[1],
              c, thickness);
  }
}

struct Trace {
  std::vector<double> t, com_x, com_y, zmp_x, zmp_y, left_x, left_y, right_x, right_y;
  std::vector<std::pair<Foot, FootPose>> footprints;  // standing feet and every landing
};

Trace run_walk(HerdtPatternGenerator& pg) {
  Trace trace;
  const double dt = pg.parameters().control_period;
  const WalkingSample& first = pg.last_sample();
  trace.footprints.push_back({Foot::left, first.left_foot.pose});
  trace.footprints.push_back({Foot::right, first.right_foot.pose});
  SupportPhase previous = first.phase;
  for (double t = 0.0; t < 17.0; t += dt) {
    VelocityCommand command{0.0, 0.0, 0.0, true};
    if (t >= 0.5 && t < 8.5) command.forward = 0.2;
    if (t >= 8.5 && t < 14.5) command = VelocityCommand{0.2, 0.0, 0.2, true};
    pg.set_command(command);
    const WalkingSample& s = pg.update();
    if (previous != SupportPhase::double_support && s.phase == SupportPhase::double_support) {
      const Foot landed = previous == SupportPhase::left_support ? Foot::right : Foot::left;
      trace.footprints.push_back({landed, (landed == Foot::left ? s.left_foot : s.right_foot).pose});
    }
    previous = s.phase;
    trace.t.push_back(s.time);
    trace.com_x.push_back(s.com_position.x());
    trace.com_y.push_back(s.com_position.y());
    trace.zmp_x.push_back(s.zmp.x());
    trace.zmp_y.push_back(s.zmp.y());
    trace.left_x.push_back(s.left_foot.pose.position.x());
    trace.left_y.push_back(s.left_foot.pose.position.y());
    trace.right_x.push_back(s.right_foot.pose.position.x());
    trace.right_y.push_back(s.right_foot.pose.position.y());
  }
  return trace;
}

void range_of(const std::vector<double>& v, double& lo, double& hi) {
  for (double x : v) {
    lo = std::min(lo, x);
    hi = std::max(hi, x);
  }
}

bool plot_plane(const HerdtPatternGenerator& pg, const Trace& trace, const std::string& path) {
  double x0 = 1e9, x1 = -1e9, y0 = 1e9, y1 = -1e9;
  range_of(trace.left_x, x0, x1);
  range_of(trace.right_x, x0, x1);
  range_of(trace.left_y, y0, y1);
  range_of(trace.right_y, y0, y1);
  x0 -= 0.2, x1 += 0.2, y0 -= 0.2, y1 += 0.2;
  const int plot_w = 1200;
  const int plot_h = static_cast<int>(plot_w * (y1 - y0) / (x1 - x0));  // equal scales
  Canvas canvas(plot_w + 120, plot_h + 110);
  Axes axes{canvas, 80, 40, plot_w, plot_h, x0, x1, y0, y1};
  axes.frame("X M", "Y M");
  const Box2d sole_right = pg.parameters().right_sole;
  const Box2d sole_left{sole_right.x_min, sole_right.x_max, -sole_right.y_max, -sole_right.y_min};
  for (const auto& [foot, pose] : trace.footprints) {
    const Rgb c = foot == Foot::left ? kGreen : kMagenta;
    draw_box(axes, pose, foot == Foot::left ? sole_left : sole_right, c, 2);
    draw_box(axes, pose, pg.zmp_box(foot), kGrey, 1);
  }
  axes.polyline(trace.zmp_x, trace.zmp_y, kRed, 2);
  axes.polyline(trace.com_x, trace.com_y, kBlue, 3);
  canvas.text(100, 50, "COM", 3, kBlue);
  canvas.text(160, 50, "ZMP", 3, kRed);
  canvas.text(220, 50, "L", 3, kGreen);
  canvas.text(240, 50, "R", 3, kMagenta);
  return canvas.write_png(path);
}

bool plot_time(const Trace& trace, const std::string& path) {
  Canvas canvas(1400, 900);
  const double t1 = trace.t.back();
  for (int axis = 0; axis < 2; ++axis) {
    const auto& com = axis == 0 ? trace.com_x : trace.com_y;
    const auto& zmp = axis == 0 ? trace.zmp_x : trace.zmp_y;
    const auto& left = axis == 0 ? trace.left_x : trace.left_y;
    const auto& right = axis == 0 ? trace.right_x : trace.right_y;
    double lo = 1e9, hi = -1e9;
    for (const auto* v : {&com, &zmp, &left, &right}) range_of(*v, lo, hi);
    const double pad = 0.05 * (hi - lo);
    Axes axes{canvas, 90, 40 + axis * 440, 1270, 360, 0.0, t1, lo - pad, hi + pad};
    axes.frame("T S", axis == 0 ? "X M" : "Y M");
    axes.polyline(trace.t, left, kGreen, 2);
    axes.polyline(trace.t, right, kMagenta, 2);
    axes.polyline(trace.t, zmp, kRed, 2);
    axes.polyline(trace.t, com, kBlue, 3);
  }
  canvas.text(110, 50, "COM", 3, kBlue);
  canvas.text(170, 50, "ZMP", 3, kRed);
  canvas.text(230, 50, "L", 3, kGreen);
  canvas.text(250, 50, "R", 3, kMagenta);
  return canvas.write_png(path);
}

}  // namespace

int main(int argc, char** argv) {
  const std::string prefix = argc > 1 ? argv[1] : "walk";
  try {
    HerdtPatternGenerator pg{PatternGeneratorParameters{}};
    const Trace trace = run_walk(pg);
    const bool ok = plot_plane(pg, trace, prefix + "_plane.png") &&
                    plot_time(trace, prefix + "_time.png");
    if (!ok) {
      std::cerr << "foothold_walk_plot: cannot write " << prefix << "_*.png\n";
      return 1;
    }
    std::cout << "wrote " << prefix << "_plane.png and " << prefix << "_time.png ("
              << trace.footprints.size() - 2 << " steps, " << pg.failed_solves()
              << " failed solves)\n";
  } catch (const std::exception& e) {
    std::cerr << "foothold_walk_plot: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
