// A tiny raster canvas and PNG writer for figures, with no plotting or image library: RGB
// pixels, lines (solid or dashed), a 3x5 pixel font (digits, capitals, a few signs), axes
// with "nice" ticks, and a PNG encoder (Sub-filtered scanlines, one fixed-Huffman deflate
// block that codes byte runs as distance-1 matches: plots are mostly blank, so a 1400x900
// figure takes tens of kB instead of the 3.8 MB of stored blocks).
//
// Header-only so that any tool can use it by linking foothold::png_canvas.
#pragma once

#include <algorithm>
#include <array>
#include <cerrno>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <stdexcept>
#include <string>
#include <vector>

namespace foothold::png {

struct Rgb {
  std::uint8_t r, g, b;
};
inline constexpr Rgb kBlack{0, 0, 0}, kWhite{255, 255, 255}, kGrey{150, 150, 150},
    kLight{225, 225, 225}, kBlue{20, 60, 220}, kRed{220, 30, 30}, kGreen{20, 150, 40},
    kMagenta{190, 30, 190}, kShade{222, 230, 250};

enum class Stroke { solid, dashed };

namespace detail {

inline std::uint32_t crc32(const std::uint8_t* data, std::size_t size) {
  std::uint32_t crc = 0xFFFFFFFFu;
  for (std::size_t i = 0; i < size; ++i) {
    crc ^= data[i];
    for (int k = 0; k < 8; ++k) crc = (crc >> 1) ^ (0xEDB88320u & (0u - (crc & 1u)));
  }
  return ~crc;
}

inline void put_u32(std::vector<std::uint8_t>& out, std::uint32_t v) {
  for (int shift = 24; shift >= 0; shift -= 8) out.push_back(static_cast<std::uint8_t>(v >> shift));
}

inline void put_chunk(std::vector<std::uint8_t>& png, const char* type,
                      const std::vector<std::uint8_t>& data) {
  put_u32(png, static_cast<std::uint32_t>(data.size()));
  const std::size_t start = png.size();
  png.insert(png.end(), type, type + 4);
  png.insert(png.end(), data.begin(), data.end());
  put_u32(png, crc32(png.data() + start, png.size() - start));
}

// Deflate bit stream (RFC 1951): bits fill bytes from the least significant one; Huffman
// codes go most significant bit first, extra bits least significant first.
class BitWriter {
 public:
  explicit BitWriter(std::vector<std::uint8_t>& out) : out_(out) {}
  void bits(std::uint32_t value, int count) {
    for (int i = 0; i < count; ++i) bit((value >> i) & 1u);
  }
  void code(std::uint32_t value, int length) {
    for (int i = length - 1; i >= 0; --i) bit((value >> i) & 1u);
  }
  void flush() {
    if (used_) out_.push_back(current_);
    current_ = 0;
    used_ = 0;
  }

 private:
  void bit(std::uint32_t b) {
    current_ = static_cast<std::uint8_t>(current_ | (b << used_));
    if (++used_ == 8) flush();
  }
  std::vector<std::uint8_t>& out_;
  std::uint8_t current_ = 0;
  int used_ = 0;
};

// The fixed literal/length code of RFC 1951 3.2.6.
inline void fixed_symbol(BitWriter& w, int symbol) {
  if (symbol < 144) w.code(0x30 + symbol, 8);
  else if (symbol < 256) w.code(0x190 + symbol - 144, 9);
  else if (symbol < 280) w.code(symbol - 256, 7);
  else w.code(0xC0 + symbol - 280, 8);
}

// A copy of `length` (3..258) bytes from distance 1: a run of the previous byte.
inline void fixed_run(BitWriter& w, int length) {
  static constexpr int kBase[29] = {3,  4,  5,  6,  7,  8,  9,  10, 11,  13,  15,  17,  19,  23, 27,
                                    31, 35, 43, 51, 59, 67, 83, 99, 115, 131, 163, 195, 227, 258};
  static constexpr int kExtra[29] = {0, 0, 0, 0, 0, 0, 0, 0, 1, 1, 1, 1, 2, 2, 2,
                                     2, 3, 3, 3, 3, 4, 4, 4, 4, 5, 5, 5, 5, 0};
  int k = 28;
  while (kBase[k] > length) --k;
  fixed_symbol(w, 257 + k);
  w.bits(static_cast<std::uint32_t>(length - kBase[k]), kExtra[k]);
  w.code(0, 5);  // distance code 0: distance 1
}

// zlib stream (RFC 1950) of `raw`: one final fixed-Huffman block, runs as matches.
inline std::vector<std::uint8_t> zlib_compress(const std::vector<std::uint8_t>& raw) {
  std::vector<std::uint8_t> z = {0x78, 0x01};
  BitWriter w(z);
  w.bits(1, 1);  // BFINAL
  w.bits(1, 2);  // BTYPE 01: fixed Huffman codes
  for (std::size_t i = 0; i < raw.size();) {
    fixed_symbol(w, raw[i]);
    std::size_t run = 0;
    while (i + 1 + run < raw.size() && raw[i + 1 + run] == raw[i]) ++run;
    std::size_t left = run;
    while (left >= 3) {
      const int length = static_cast<int>(std::min<std::size_t>(left, 258));
      fixed_run(w, length);
      left -= static_cast<std::size_t>(length);
    }
    for (; left > 0; --left) fixed_symbol(w, raw[i]);
    i += 1 + run;
  }
  fixed_symbol(w, 256);  // end of block
  w.flush();
  std::uint32_t a = 1, b = 0;  // Adler-32 of the uncompressed data
  for (std::uint8_t v : raw) {
    a = (a + v) % 65521;
    b = (b + a) % 65521;
  }
  put_u32(z, (b << 16) | a);
  return z;
}

// 3 x 5 glyphs, '#' = ink. Letters are capitals only (text is upper-cased when drawn).
inline const char* const* glyph(char ch) {
  static const char* const glyphs[][6] = {
      {"0", "###", "#.#", "#.#", "#.#", "###"}, {"1", ".#.", "##.", ".#.", ".#.", "###"},
      {"2", "###", "..#", "###", "#..", "###"}, {"3", "###", "..#", "###", "..#", "###"},
      {"4", "#.#", "#.#", "###", "..#", "..#"}, {"5", "###", "#..", "###", "..#", "###"},
      {"6", "###", "#..", "###", "#.#", "###"}, {"7", "###", "..#", "..#", "..#", "..#"},
      {"8", "###", "#.#", "###", "#.#", "###"}, {"9", "###", "#.#", "###", "..#", "###"},
      {"A", ".#.", "#.#", "###", "#.#", "#.#"}, {"B", "##.", "#.#", "##.", "#.#", "##."},
      {"C", "###", "#..", "#..", "#..", "###"}, {"D", "##.", "#.#", "#.#", "#.#", "##."},
      {"E", "###", "#..", "###", "#..", "###"}, {"F", "###", "#..", "###", "#..", "#.."},
      {"G", "###", "#..", "#.#", "#.#", "###"}, {"H", "#.#", "#.#", "###", "#.#", "#.#"},
      {"I", "###", ".#.", ".#.", ".#.", "###"}, {"J", "..#", "..#", "..#", "#.#", "###"},
      {"K", "#.#", "#.#", "##.", "#.#", "#.#"}, {"L", "#..", "#..", "#..", "#..", "###"},
      {"M", "#.#", "###", "###", "#.#", "#.#"}, {"N", "##.", "#.#", "#.#", "#.#", "#.#"},
      {"O", "###", "#.#", "#.#", "#.#", "###"}, {"P", "###", "#.#", "###", "#..", "#.."},
      {"Q", "###", "#.#", "#.#", "###", "..#"}, {"R", "###", "#.#", "##.", "#.#", "#.#"},
      {"S", "###", "#..", "###", "..#", "###"}, {"T", "###", ".#.", ".#.", ".#.", ".#."},
      {"U", "#.#", "#.#", "#.#", "#.#", "###"}, {"V", "#.#", "#.#", "#.#", "#.#", ".#."},
      {"W", "#.#", "#.#", "###", "###", "#.#"}, {"X", "#.#", "#.#", ".#.", "#.#", "#.#"},
      {"Y", "#.#", "#.#", ".#.", ".#.", ".#."}, {"Z", "###", "..#", ".#.", "#..", "###"},
      {"-", "...", "...", "###", "...", "..."}, {".", "...", "...", "...", "...", ".#."},
      {":", "...", ".#.", "...", ".#.", "..."}, {"/", "..#", "..#", ".#.", "#..", "#.."},
      {"(", ".#.", "#..", "#..", "#..", ".#."}, {")", ".#.", "..#", "..#", "..#", ".#."},
      {"=", "...", "###", "...", "###", "..."}, {"+", "...", ".#.", "###", ".#.", "..."},
      {",", "...", "...", "...", ".#.", "#.."}, {"%", "#.#", "..#", ".#.", "#..", "#.#"}};
  for (const auto& g : glyphs)
    if (g[0][0] == ch) return g + 1;
  return nullptr;  // blank (also ' ')
}

}  // namespace detail

/// Writes `size` bytes to the file `path` (created or truncated); throws std::runtime_error
/// "cannot write '<path>': <errno text>".
inline void write_file(const std::string& path, const void* data, std::size_t size) {
  std::FILE* file = std::fopen(path.c_str(), "wb");
  if (!file) throw std::runtime_error("cannot write '" + path + "': " + std::strerror(errno));
  const bool written = std::fwrite(data, 1, size, file) == size;
  const int write_errno = errno;
  const bool closed = std::fclose(file) == 0;
  if (!written || !closed)
    throw std::runtime_error("cannot write '" + path + "': " +
                             std::strerror(written ? errno : write_errno));
}

class Canvas {
 public:
  Canvas(int width, int height)
      : width_(width), height_(height),
        pixels_(3u * static_cast<std::size_t>(width) * static_cast<std::size_t>(height), 255) {}
  int width() const { return width_; }
  int height() const { return height_; }

  void set(int x, int y, Rgb c) {
    if (x < 0 || y < 0 || x >= width_ || y >= height_) return;
    std::uint8_t* p = &pixels_[3u * (static_cast<std::size_t>(y) * width_ + x)];
    p[0] = c.r;
    p[1] = c.g;
    p[2] = c.b;
  }
  void fill_rect(int x0, int y0, int x1, int y1, Rgb c) {
    for (int y = y0; y <= y1; ++y)
      for (int x = x0; x <= x1; ++x) set(x, y, c);
  }
  void dot(double x, double y, int radius, Rgb c) {
    const int cx = static_cast<int>(std::lround(x)), cy = static_cast<int>(std::lround(y));
    for (int dy = -radius; dy <= radius; ++dy)
      for (int dx = -radius; dx <= radius; ++dx)
        if (dx * dx + dy * dy <= radius * radius) set(cx + dx, cy + dy, c);
  }
  /// A line in pixel coordinates. `dash_phase` (pixels along a dashed polyline) carries the
  /// dash pattern over from one segment to the next; it is advanced by the segment length.
  void line(double x0, double y0, double x1, double y1, Rgb c, int thickness = 1,
            Stroke stroke = Stroke::solid, double* dash_phase = nullptr) {
    constexpr double kDashOn = 9.0, kDashPeriod = 15.0;
    const double length = std::hypot(x1 - x0, y1 - y0);
    const int steps = static_cast<int>(std::max(std::abs(x1 - x0), std::abs(y1 - y0))) + 1;
    const double phase0 = dash_phase ? *dash_phase : 0.0;
    for (int i = 0; i <= steps; ++i) {
      const double s = static_cast<double>(i) / steps;
      if (stroke == Stroke::dashed && std::fmod(phase0 + s * length, kDashPeriod) >= kDashOn)
        continue;
      dot(x0 + s * (x1 - x0), y0 + s * (y1 - y0), thickness / 2, c);
    }
    if (dash_phase) *dash_phase = std::fmod(phase0 + length, kDashPeriod);
  }
  /// Text in the 3x5 font, `scale` pixels per font pixel, top-left at (x, y).
  void text(int x, int y, const std::string& s, int scale, Rgb c) {
    for (char ch : s) {
      const char upper = (ch >= 'a' && ch <= 'z') ? static_cast<char>(ch - 'a' + 'A') : ch;
      if (const char* const* g = detail::glyph(upper))
        for (int row = 0; row < 5; ++row)
          for (int col = 0; col < 3; ++col)
            if (g[row][col] == '#') fill_rect(x + col * scale, y + row * scale,
                                              x + (col + 1) * scale - 1, y + (row + 1) * scale - 1, c);
      x += 4 * scale;
    }
  }
  /// A legend entry with its top-left at (x, y): a short line in the stroke, then the label.
  void legend(int x, int y, const std::string& label, Rgb c, Stroke stroke) {
    line(x, y + 5, x + 36, y + 5, c, 2, stroke);
    text(x + 44, y, label, 2, kBlack);
  }
  static int text_width(const std::string& s, int scale) {
    return s.empty() ? 0 : static_cast<int>(s.size()) * 4 * scale - scale;
  }

  /// The PNG file's bytes (8-bit RGB).
  std::vector<std::uint8_t> encode_png() const {
    std::vector<std::uint8_t> png = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1A, '\n'};
    std::vector<std::uint8_t> header;
    detail::put_u32(header, static_cast<std::uint32_t>(width_));
    detail::put_u32(header, static_cast<std::uint32_t>(height_));
    header.insert(header.end(), {8, 2, 0, 0, 0});  // 8 bits, RGB, deflate, filters, no interlace
    detail::put_chunk(png, "IHDR", header);
    // Filter "Sub" (1) on every scanline: blank stretches become runs of zeros.
    const std::size_t stride = 3u * static_cast<std::size_t>(width_);
    std::vector<std::uint8_t> raw;
    raw.reserve((stride + 1) * static_cast<std::size_t>(height_));
    for (int y = 0; y < height_; ++y) {
      const std::uint8_t* row = &pixels_[stride * static_cast<std::size_t>(y)];
      raw.push_back(1);
      for (std::size_t i = 0; i < stride; ++i)
        raw.push_back(static_cast<std::uint8_t>(row[i] - (i >= 3 ? row[i - 3] : 0)));
    }
    detail::put_chunk(png, "IDAT", detail::zlib_compress(raw));
    detail::put_chunk(png, "IEND", {});
    return png;
  }

  /// Writes the PNG file; throws std::runtime_error naming the path and the errno text.
  void write_png(const std::string& path) const;

 private:
  int width_, height_;
  std::vector<std::uint8_t> pixels_;
};

inline void Canvas::write_png(const std::string& path) const {
  const std::vector<std::uint8_t> png = encode_png();
  write_file(path, png.data(), png.size());
}

/// A tick spacing of 1, 2 or 5 times a power of ten giving about `target` intervals.
inline double nice_step(double span, double target = 6.0) {
  if (!(span > 0.0) || !std::isfinite(span)) return 1.0;
  const double raw = span / target, magnitude = std::pow(10.0, std::floor(std::log10(raw)));
  for (double m : {1.0, 2.0, 5.0})
    if (m * magnitude >= raw) return m * magnitude;
  return 10.0 * magnitude;
}

/// `v` with as many decimals as the tick spacing `step` needs.
inline std::string format_tick(double v, double step) {
  char buffer[32];
  const int decimals = step >= 1 ? 0 : static_cast<int>(std::ceil(-std::log10(step) - 1e-9));
  std::snprintf(buffer, sizeof buffer, "%.*f", decimals, std::abs(v) < 1e-12 * step ? 0.0 : v);
  return buffer;
}

/// A plot area of a canvas mapping data coordinates to pixels.
struct Axes {
  Canvas& canvas;
  int left, top, width, height;
  double x_min, x_max, y_min, y_max;

  double px(double x) const { return left + (x - x_min) / (x_max - x_min) * width; }
  double py(double y) const { return top + height - (y - y_min) / (y_max - y_min) * height; }

  void line(double x0, double y0, double x1, double y1, Rgb c, int thickness = 1) const {
    canvas.line(px(x0), py(y0), px(x1), py(y1), c, thickness);
  }
  /// Polyline through `point(i)` (a pair of data coordinates) for i in [0, n); a
  /// non-finite point breaks the line.
  template <class PointAt>
  void polyline(std::size_t n, PointAt point, Rgb c, int thickness = 2,
                Stroke stroke = Stroke::solid) const {
    double phase = 0.0;
    bool have_previous = false;
    double x_prev = 0.0, y_prev = 0.0;
    for (std::size_t i = 0; i < n; ++i) {
      const auto [x, y] = point(i);
      if (!std::isfinite(x) || !std::isfinite(y)) {
        have_previous = false;
        continue;
      }
      if (have_previous)
        canvas.line(px(x_prev), py(y_prev), px(x), py(y), c, thickness, stroke, &phase);
      x_prev = x;
      y_prev = y;
      have_previous = true;
    }
  }
  /// Grid, tick labels, frame, and the axis labels (x under the axis, y above it).
  void frame(const std::string& x_label, const std::string& y_label) const {
    const double xs = nice_step(x_max - x_min), ys = nice_step(y_max - y_min);
    for (double x = std::ceil(x_min / xs) * xs; x <= x_max + 1e-9 * xs; x += xs) {
      canvas.line(px(x), top, px(x), top + height, kLight);
      const std::string label = format_tick(x, xs);
      canvas.text(static_cast<int>(px(x)) - Canvas::text_width(label, 2) / 2, top + height + 6,
                  label, 2, kBlack);
    }
    for (double y = std::ceil(y_min / ys) * ys; y <= y_max + 1e-9 * ys; y += ys) {
      canvas.line(left, py(y), left + width, py(y), kLight);
      const std::string label = format_tick(y, ys);
      canvas.text(left - 8 - Canvas::text_width(label, 2), static_cast<int>(py(y)) - 5, label, 2,
                  kBlack);
    }
    canvas.line(left, top, left + width, top, kBlack);
    canvas.line(left, top + height, left + width, top + height, kBlack);
    canvas.line(left, top, left, top + height, kBlack);
    canvas.line(left + width, top, left + width, top + height, kBlack);
    canvas.text(left + width / 2 - Canvas::text_width(x_label, 2) / 2, top + height + 24, x_label,
                2, kBlack);
    canvas.text(left, top - 16, y_label, 2, kBlack);
  }
};

}  // namespace foothold::png
