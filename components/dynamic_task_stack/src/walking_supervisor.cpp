#include "foothold/stack/walking_supervisor.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace foothold::stack {

namespace {

constexpr double kInfinity = std::numeric_limits<double>::infinity();
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

double yaw_of(const Eigen::Matrix3d& R) { return std::atan2(R(1, 0), R(0, 0)); }

}  // namespace

WalkingSupervisor::WalkingSupervisor(const WalkingStackParameters& parameters,
                                     const std::array<SoleGeometry, 2>& soles)
    : p_(parameters),
      soles_(soles),
      swing_{SwingFootTask(parameters.step_height, parameters.hold_below),
             SwingFootTask(parameters.step_height, parameters.hold_below)} {
  for (int f = 0; f < 2; ++f) {
    auto& foot = feet_[static_cast<std::size_t>(f)];
    for (int i = 0; i < 4; ++i) foot.points.push_back(sole_corner(f, i));
    foot.seen = foot.points;
    foot.point_since.assign(4, -kInfinity);   // standing from the start: no ramp
    foot.in_solver.assign(4, 1);
    foot.point_missing_since.assign(4, kNaN);
    foot.first_case = ContactCase::support;
  }
  for (auto& points : reported_) points.reserve(64);   // a detector set holds at most 32
  plane_.reserve(64);
}

void WalkingSupervisor::update(double time, const WalkingTarget* target,
                               const std::vector<ObservedContact>* contacts,
                               const std::array<Eigen::Vector3d, 2>& ankles) {
  update_modes(time, target, ankles);
  accept_contacts(time, contacts);
  select_solver_points(time);
}

void WalkingSupervisor::retarget(const WalkingTasks& tasks, double time, const WalkingTarget* target) {
  tasks.contact_forces->clear();
  for (int f = 0; f < 2; ++f) {
    const auto fi = static_cast<std::size_t>(f);
    const auto& foot = feet_[fi];
    // The foot the generator lifts next unloads over the end of the double support.
    double unload_left = kInfinity;
    if (target && target->swing_foot < 0 && target->next_lift == f && feet_[1 - fi].mode == FootMode::support)
      unload_left = target->time_to_lift;
    // The ground under the foot: the tilted plane its landing was planned on, else level.
    const Eigen::Vector3d normal = foot.target_level ? Eigen::Vector3d::UnitZ() : Eigen::Vector3d(foot.target_rotation.col(2));
    for (std::size_t i = 0; i < foot.points.size(); ++i)
      if (foot.in_solver[i]) tasks.contact_forces->add_point(time, foot.point_since[i], unload_left, normal);
    tasks::SwingFoot& swing = *tasks.swing[fi];
    swing.set_active(foot.mode == FootMode::swing);
    if (swing.active()) swing.set_target(swing_[fi], foot.target, foot.target_rotation, foot.t_land);
    for (std::size_t i = 0; i < 4; ++i) {
      tasks::FootExtreme& extreme = *tasks.extremes[fi][i];
      extreme.set_active(foot.mode == FootMode::landing && foot.selection.bring_down[i]);
      if (!extreme.active()) continue;
      // The landing height of this corner: the sole's (level) or the tilted sole plane's.
      extreme.set_ground(foot.target_level
                             ? foot.target.z() + p_.sole_height
                             : (foot.target + foot.target_rotation * sole_corner(f, static_cast<int>(i))).z());
    }
  }
}

Eigen::Vector3d WalkingSupervisor::sole_corner(int f, int i) const {
  const Eigen::Vector2d& c = soles_[static_cast<std::size_t>(f)].extremes[static_cast<std::size_t>(i)];
  return Eigen::Vector3d(c.x(), c.y(), p_.sole_height);
}

Eigen::Vector3d WalkingSupervisor::ankle_target(const Eigen::Isometry3d& sole_pose) const {
  return sole_pose.translation() - sole_pose.linear() * Eigen::Vector3d(0, 0, p_.sole_height);
}

void WalkingSupervisor::set_landing_target(FootState& foot, const Eigen::Isometry3d& landing) const {
  foot.target = ankle_target(landing);
  const Eigen::Matrix3d& R = landing.linear();
  // A level step (the sole's normal exactly up) is turned by its yaw alone; a step the
  // generator planned on a slope or a tilted top keeps its whole orientation.
  foot.target_level = R(0, 2) == 0.0 && R(1, 2) == 0.0;
  foot.target_rotation =
      foot.target_level ? Eigen::AngleAxisd(yaw_of(R), Eigen::Vector3d::UnitZ()).toRotationMatrix() : R;
}

void WalkingSupervisor::add_point(int f, const Eigen::Vector3d& local, double time) {
  auto& foot = feet_[static_cast<std::size_t>(f)];
  for (const auto& p : foot.seen)
    if ((p - local).norm() < 1e-3) return;   // already known in this contact phase
  foot.seen.push_back(local);
  foot.points.push_back(local);
  foot.point_since.push_back(time);
  foot.point_missing_since.push_back(kNaN);
  foot.in_solver.push_back(0);
}

void WalkingSupervisor::select_solver_points(double time) {
  for (auto& foot : feet_) {
    for (std::size_t i = 0; i < foot.points.size(); ++i) {
      const bool pivot = static_cast<int>(i) == foot.pivots[0] || static_cast<int>(i) == foot.pivots[1];
      const char in = foot.mode != FootMode::landing || pivot;
      if (in && !foot.in_solver[i]) foot.point_since[i] = time;
      foot.in_solver[i] = in;
    }
  }
}

void WalkingSupervisor::keep_widest_points(int f) {
  // A dense sole sampling may report many points; four spanning the largest area carry the
  // same support polygon with fewer force variables (and keep the solver's size bounded).
  auto& foot = feet_[static_cast<std::size_t>(f)];
  const std::size_t n = foot.points.size();
  if (n <= 4) return;
  std::array<std::size_t, 4> best{0, 1, 2, 3};
  double best_score = -1.0;
  for (std::size_t a = 0; a < n; ++a)
    for (std::size_t b = a + 1; b < n; ++b)
      for (std::size_t c = b + 1; c < n; ++c)
        for (std::size_t d = c + 1; d < n; ++d) {
          const std::array<std::size_t, 4> pick{a, b, c, d};
          std::vector<Eigen::Vector2d> plane;
          double spread = 0.0;
          for (std::size_t i : pick) {
            plane.push_back(foot.points[i].head<2>());
            for (std::size_t j : pick) spread += (foot.points[i] - foot.points[j]).norm();
          }
          // Four that make a support first (area, holding the point below the ankle), then
          // area; on a line (no area) the most spread-out points.
          const double area = convex_area(plane);
          const bool support = area >= p_.min_support_area &&
                               depth_inside(plane, soles_[static_cast<std::size_t>(f)].center) >= p_.min_center_depth;
          const double score = (support ? 1.0 : 0.0) + area + 1e-6 * spread;
          if (score > best_score) best_score = score, best = pick;
        }
  std::vector<Eigen::Vector3d> points;
  std::vector<double> since, missing;
  std::vector<char> in_solver;
  for (std::size_t i : best) {
    points.push_back(foot.points[i]);
    since.push_back(foot.point_since[i]);
    missing.push_back(foot.point_missing_since[i]);
    in_solver.push_back(foot.in_solver[i]);
  }
  foot.points = std::move(points);
  foot.point_since = std::move(since);
  foot.point_missing_since = std::move(missing);
  foot.in_solver = std::move(in_solver);
}

ExtremeSelection WalkingSupervisor::classify_points(int f) {
  auto& plane = plane_;   // kept: its capacity serves every tick
  plane.clear();
  for (const auto& p : feet_[static_cast<std::size_t>(f)].points) plane.push_back(p.head<2>());
  return select_extremes(soles_[static_cast<std::size_t>(f)], plane, 1e-3, p_.min_support_area,
                         p_.min_center_depth);
}

void WalkingSupervisor::release_points(double time, const std::array<std::vector<Eigen::Vector3d>, 2>& reported) {
  // A point the detector has not reported for `release_time` left the terrain (the foot rolled
  // off an edge, or lifts): it leaves the solver, so that the solver never leans on a point the
  // robot no longer touches. A support left with fewer than 3 points rotates down again (IV-D).
  for (int f = 0; f < 2; ++f) {
    auto& foot = feet_[static_cast<std::size_t>(f)];
    // Only a foot that still touches somewhere has rolled off points; a foot the detector does
    // not see at all (bouncing, unloading before lift-off) keeps its contacts.
    if (foot.mode == FootMode::swing || p_.release_time <= 0.0) continue;
    if (reported[static_cast<std::size_t>(f)].empty()) {
      std::fill(foot.point_missing_since.begin(), foot.point_missing_since.end(), kNaN);
      continue;
    }
    bool released = false;
    for (std::size_t i = 0; i < foot.points.size();) {
      bool seen_now = false;
      for (const auto& r : reported[static_cast<std::size_t>(f)]) seen_now = seen_now || (r - foot.points[i]).norm() < 1e-3;
      if (seen_now || std::isnan(foot.point_missing_since[i])) foot.point_missing_since[i] = seen_now ? kNaN : time;
      if (!seen_now && time - foot.point_missing_since[i] >= p_.release_time) {
        for (std::size_t k = 0; k < foot.seen.size(); ++k)
          if ((foot.seen[k] - foot.points[i]).norm() < 1e-3) {
            foot.seen.erase(foot.seen.begin() + static_cast<std::ptrdiff_t>(k));
            break;
          }
        foot.points.erase(foot.points.begin() + static_cast<std::ptrdiff_t>(i));
        foot.point_since.erase(foot.point_since.begin() + static_cast<std::ptrdiff_t>(i));
        foot.point_missing_since.erase(foot.point_missing_since.begin() + static_cast<std::ptrdiff_t>(i));
        foot.in_solver.erase(foot.in_solver.begin() + static_cast<std::ptrdiff_t>(i));
        ++counters_.released_points;
        released = true;
        continue;
      }
      ++i;
    }
    if (released) {
      // The points still touching take over (a foot that rolled off an edge stands on what is
      // left under it), including those dropped earlier as not the widest: they enter with a
      // fresh force ramp, and keep_widest_points picks four of them again.
      for (const auto& r : reported[static_cast<std::size_t>(f)]) {
        bool known = false;
        for (const auto& p : foot.points) known = known || (p - r).norm() < 1e-3;
        if (known) continue;
        foot.points.push_back(r);
        foot.point_since.push_back(time);
        foot.point_missing_since.push_back(kNaN);
        foot.in_solver.push_back(0);
      }
      foot.seen = foot.points;
    }
    if (foot.mode == FootMode::support && !foot.points.empty()) {
      const ExtremeSelection now = classify_points(f);
      if (now.contact_case != ContactCase::support) {
        foot.mode = FootMode::landing;   // pivots: classified again once the points are pruned
        foot.selection = now;
      }
    }
  }
}

void WalkingSupervisor::accept_contacts(double time, const std::vector<ObservedContact>* observed) {
  if (!observed) return;   // no detector: the assumed contacts stay
  const std::vector<ObservedContact>& contacts = *observed;
  auto& reported = reported_;
  for (auto& points : reported) points.clear();
  for (const auto& c : contacts) {
    const bool finite = c.local.allFinite() && (c.foot == 0 || c.foot == 1);
    bool on_sole = false;
    if (finite) {
      const auto& sole = soles_[static_cast<std::size_t>(c.foot)].extremes;
      const double x_min = std::min({sole[0].x(), sole[1].x(), sole[2].x(), sole[3].x()});
      const double x_max = std::max({sole[0].x(), sole[1].x(), sole[2].x(), sole[3].x()});
      const double y_min = std::min({sole[0].y(), sole[1].y(), sole[2].y(), sole[3].y()});
      const double y_max = std::max({sole[0].y(), sole[1].y(), sole[2].y(), sole[3].y()});
      const double tol = p_.sole_tolerance;
      on_sole = c.local.x() >= x_min - tol && c.local.x() <= x_max + tol && c.local.y() >= y_min - tol &&
                c.local.y() <= y_max + tol && std::abs(c.local.z() - p_.sole_height) <= tol;
    }
    if (!on_sole) {
      ++counters_.rejected_contacts;
      continue;
    }
    reported[static_cast<std::size_t>(c.foot)].push_back(c.local);
    auto& foot = feet_[static_cast<std::size_t>(c.foot)];
    if (foot.mode == FootMode::swing) {
      // Contacts count only once the foot comes down (second phase of the swing).
      if (!swing_[static_cast<std::size_t>(c.foot)].in_second_phase(time)) continue;
      const std::size_t before = foot.points.size();
      add_point(c.foot, c.local, time);
      if (foot.points.size() != before) foot.mode = FootMode::landing;
    } else {
      const std::size_t before = foot.points.size();
      add_point(c.foot, c.local, time);
      if (foot.mode == FootMode::landing && foot.points.size() != before && foot.selection.count() > 0) {
        // Section IV-D: the new contact removes the task of the closest extreme still selected.
        const auto& sole = soles_[static_cast<std::size_t>(c.foot)];
        const int closest = closest_selected_extreme(sole, foot.selection, c.local.head<2>());
        if (closest >= 0) foot.selection.bring_down[static_cast<std::size_t>(closest)] = false;
      }
    }
  }
  release_points(time, reported);
  for (int f = 0; f < 2; ++f) keep_widest_points(f);
  // A foot whose contacts just appeared: classify the landing; three points make a support.
  for (int f = 0; f < 2; ++f) {
    auto& foot = feet_[static_cast<std::size_t>(f)];
    if (foot.mode != FootMode::landing) continue;
    const ExtremeSelection now = classify_points(f);
    foot.pivots = now.pivots;
    if (foot.first_case == ContactCase::none) {
      foot.selection = now;
      foot.first_case = foot.selection.contact_case;
      if (foot.first_case == ContactCase::one_point) ++counters_.one_point_landings;
      if (foot.first_case == ContactCase::two_points_1_3 || foot.first_case == ContactCase::two_points_2_2)
        ++counters_.two_point_landings;
      if (foot.first_case == ContactCase::patch) ++counters_.patch_landings;
    }
    if (now.contact_case == ContactCase::support) {
      foot.mode = FootMode::support;
      foot.selection = ExtremeSelection{};
      if (foot.stepping) ++counters_.steps;
      foot.stepping = false;
    } else if (now.contact_case == ContactCase::patch || foot.selection.count() == 0) {
      // A patch's extremes follow its edge facing the centre as points are added; otherwise
      // every selected extreme was reached without a third point: select again.
      foot.selection = now;
    }
  }
}

void WalkingSupervisor::start_swing(int f, double time, const WalkingTarget& target,
                                    const Eigen::Vector3d& ankle) {
  auto& foot = feet_[static_cast<std::size_t>(f)];
  const auto fi = static_cast<std::size_t>(f);
  foot.mode = FootMode::swing;
  foot.points.clear();
  foot.point_since.clear();
  foot.point_missing_since.clear();
  foot.in_solver.clear();
  foot.pivots = {-1, -1};
  foot.seen.clear();
  foot.stepping = true;
  foot.first_case = ContactCase::none;
  foot.selection = ExtremeSelection{};
  set_landing_target(foot, target.landing[fi]);
  foot.t_lift = time;
  foot.t_land = std::max(target.landing_time[fi], time + 0.1);
  swing_[fi].start(ankle, foot.target, foot.t_lift, foot.t_land);
}

void WalkingSupervisor::update_modes(double time, const WalkingTarget* target,
                                     const std::array<Eigen::Vector3d, 2>& ankles) {
  const int previous = last_swing_phase_;
  last_swing_phase_ = target ? target->swing_foot : -1;
  if (!target) {
    pending_lift_ = -1;
    return;
  }
  const int f = target->swing_foot;
  if (f != previous) pending_lift_ = f;   // a new single support of the generator: a step
  if (f < 0 || f > 1) return;
  const auto fi = static_cast<std::size_t>(f);
  auto& foot = feet_[fi];
  if (pending_lift_ == f && foot.mode == FootMode::support && target->has_landing[fi]) {
    if (feet_[1 - fi].mode != FootMode::support) {
      if (!lift_postponed_) ++counters_.postponed_lifts;   // a late landing: wait for it
      lift_postponed_ = true;
      return;
    }
    lift_postponed_ = false;
    pending_lift_ = -1;
    start_swing(f, time, *target, ankles[fi]);
  } else if (foot.mode == FootMode::swing && target->has_landing[fi]) {
    // The generator may still move the landing (until its freeze window).
    set_landing_target(foot, target->landing[fi]);
    swing_[fi].set_landing(foot.target);
  }
}

}  // namespace foothold::stack
