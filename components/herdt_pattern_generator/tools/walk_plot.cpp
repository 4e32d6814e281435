// foothold_walk_plot: runs the pattern generator core for a straight-then-turn walk and
// writes two PNG images (foothold::png, the walk recorder's small rasteriser and PNG writer).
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
#include <cstdio>
#include <iostream>
#include <string>
#include <vector>

#include "foothold/recorder/png_canvas.hpp"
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

using foothold::png::Axes;
using foothold::png::Canvas;
using foothold::png::kBlue;
using foothold::png::kGreen;
using foothold::png::kGrey;
using foothold::png::kMagenta;
using foothold::png::kRed;
using foothold::png::Rgb;

void plot(const Axes& axes, const std::vector<double>& xs, const std::vector<double>& ys, Rgb c,
          int thickness) {
  axes.polyline(xs.size(), [&](std::size_t i) { return std::pair(xs[i], ys[i]); }, c, thickness);
}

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

void plot_plane(const HerdtPatternGenerator& pg, const Trace& trace, const std::string& path) {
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
  plot(axes, trace.zmp_x, trace.zmp_y, kRed, 2);
  plot(axes, trace.com_x, trace.com_y, kBlue, 3);
  canvas.text(100, 50, "COM", 3, kBlue);
  canvas.text(160, 50, "ZMP", 3, kRed);
  canvas.text(220, 50, "L", 3, kGreen);
  canvas.text(240, 50, "R", 3, kMagenta);
  canvas.write_png(path);
}

void plot_time(const Trace& trace, const std::string& path) {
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
    plot(axes, trace.t, left, kGreen, 2);
    plot(axes, trace.t, right, kMagenta, 2);
    plot(axes, trace.t, zmp, kRed, 2);
    plot(axes, trace.t, com, kBlue, 3);
  }
  canvas.text(110, 50, "COM", 3, kBlue);
  canvas.text(170, 50, "ZMP", 3, kRed);
  canvas.text(230, 50, "L", 3, kGreen);
  canvas.text(250, 50, "R", 3, kMagenta);
  canvas.write_png(path);
}

}  // namespace

int main(int argc, char** argv) {
  const std::string prefix = argc > 1 ? argv[1] : "walk";
  try {
    HerdtPatternGenerator pg{PatternGeneratorParameters{}};
    const Trace trace = run_walk(pg);
    plot_plane(pg, trace, prefix + "_plane.png");   // throws naming the file it cannot write
    plot_time(trace, prefix + "_time.png");
    std::cout << "wrote " << prefix << "_plane.png and " << prefix << "_time.png ("
              << trace.footprints.size() - 2 << " steps, " << pg.failed_solves()
              << " failed solves)\n";
  } catch (const std::exception& e) {
    std::cerr << "foothold_walk_plot: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
