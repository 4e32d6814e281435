#include "foothold/sim/terrain.hpp"

#include <algorithm>
#include <cmath>
#include <utility>
#include <limits>

namespace foothold::sim {

double box_signed_distance(const Eigen::Vector3d& p, const Eigen::Vector3d& half,
                           Eigen::Vector3d* normal, const Eigen::Vector3d& up) {
  const Eigen::Vector3d excess = p.cwiseAbs() - half;   // > 0 outside along that axis
  if ((excess.array() <= 0.0).all()) {
    // Inside: the nearest face decides (the least negative excess), but never a face that
    // looks down: terrain is reached from above, and the bottom of an obstacle resting on
    // the ground must not pull a point that went in deeper than half its height through it.
    int best = -1;
    double best_excess = -1e300;
    for (int axis = 0; axis < 3; ++axis) {
      const double sign = p[axis] >= 0 ? 1.0 : -1.0;
      if (sign * up[axis] < -0.7) continue;
      if (excess[axis] > best_excess) {
        best_excess = excess[axis];
        best = axis;
      }
    }
    *normal = Eigen::Vector3d::Zero();
    (*normal)[best] = p[best] >= 0 ? 1.0 : -1.0;
    return best_excess;
  }
  const Eigen::Vector3d outside = excess.cwiseMax(0.0);
  const double distance = outside.norm();
  for (int k = 0; k < 3; ++k) (*normal)[k] = p[k] >= 0 ? outside[k] : -outside[k];
  *normal /= distance;
  return distance;
}

namespace {
// Liang-Barsky: narrows [t0, t1] to where lo <= a + t d <= hi.
bool clip_to_slab(double a, double d, double lo, double hi, double* t0, double* t1) {
  if (std::abs(d) < 1e-15) return a >= lo && a <= hi;
  double enter = (lo - a) / d, leave = (hi - a) / d;
  if (enter > leave) std::swap(enter, leave);
  *t0 = std::max(*t0, enter);
  *t1 = std::min(*t1, leave);
  return *t0 <= *t1;
}
}  // namespace

bool clip_segment_over_face(const Eigen::Vector3d& a, const Eigen::Vector3d& d, double half_x, double half_y,
                            double z_min, double z_max, double* t0, double* t1) {
  return clip_to_slab(a.x(), d.x(), -half_x, half_x, t0, t1) && clip_to_slab(a.y(), d.y(), -half_y, half_y, t0, t1) &&
         clip_to_slab(a.z(), d.z(), z_min, z_max, t0, t1);
}

EdgeOverFace edge_over_face(const TerrainEdge& edge, const Face& face, double z_min, double z_max) {
  EdgeOverFace out;
  // Cheap rejection: the edge's bounding sphere against the face's box of heights.
  const double reach = Eigen::Vector3d(face.half_x, face.half_y, std::max(std::abs(z_min), std::abs(z_max))).norm();
  if ((0.5 * (edge.a + edge.b) - face.centre).norm() > reach + 0.5 * (edge.b - edge.a).norm()) return out;
  const Eigen::Vector3d a = face.rotation.transpose() * (edge.a - face.centre);
  const Eigen::Vector3d d = face.rotation.transpose() * (edge.b - edge.a);
  double t0 = 0.0, t1 = 1.0;
  if (!clip_segment_over_face(a, d, face.half_x, face.half_y, z_min, z_max, &t0, &t1)) return out;
  out.found = true;
  out.ends[0] = a + t0 * d;
  out.ends[1] = a + t1 * d;
  out.counted[0] = t0 != 0.0;
  return out;
}

Terrain::Terrain(const Scene& scene)
    : has_ground_(scene.has_ground),
      ground_height_(scene.ground_height),
      ground_friction_(scene.ground_friction) {
  boxes_.reserve(scene.boxes.size());
  for (const auto& b : scene.boxes)
    boxes_.push_back({b.orientation.normalized().toRotationMatrix(), b.position, b.size / 2, b.friction,
                      (b.size / 2).norm()});
  for (std::size_t i = 0; i < boxes_.size(); ++i) {
    const Box& box = boxes_[i];
    // The top face: the face whose outward normal has the largest world z.
    int axis = 0;
    double sign = 1.0;
    for (int k = 0; k < 3; ++k)
      for (const double s : {1.0, -1.0})
        if (s * box.rotation(2, k) > sign * box.rotation(2, axis)) {
          axis = k;
          sign = s;
        }
    if (sign * box.rotation(2, axis) < std::sqrt(0.5)) continue;
    const int u = (axis + 1) % 3, v = (axis + 2) % 3;
    const Eigen::Vector3d centre = box.centre + sign * box.half[axis] * box.rotation.col(axis);
    const Eigen::Vector3d eu = box.half[u] * box.rotation.col(u), ev = box.half[v] * box.rotation.col(v);
    const Eigen::Vector3d corners[4] = {centre + eu + ev, centre - eu + ev, centre - eu - ev, centre + eu - ev};
    for (int k = 0; k < 4; ++k)
      top_edges_.push_back({corners[k], corners[(k + 1) % 4], box.friction, static_cast<int>(i) + 1});
  }
}

TerrainQuery Terrain::query(const Eigen::Vector3d& point) const {
  TerrainQuery best;
  if (has_ground_) {
    best.distance = point.z() - ground_height_;
    best.normal = Eigen::Vector3d::UnitZ();
    best.friction = ground_friction_;
    best.primitive = 0;
  }
  for (std::size_t i = 0; i < boxes_.size(); ++i) {
    const Box& box = boxes_[i];
    // Exact pruning: outside its bounding sphere a box is farther than the sphere, so a box
    // that cannot beat the nearest primitive so far is not evaluated.
    const double bound = (point - box.centre).norm() - box.radius;
    if (bound > 0.0 && bound >= best.distance) continue;
    Eigen::Vector3d normal_box;
    const double d = box_signed_distance(box.rotation.transpose() * (point - box.centre), box.half,
                                         &normal_box, box.rotation.transpose().col(2));
    if (d < best.distance) {
      best.distance = d;
      best.normal = box.rotation * normal_box;
      best.friction = box.friction;
      best.primitive = static_cast<int>(i) + 1;
    }
  }
  return best;
}

double Terrain::height_below(double x, double y, double from_z) const {
  double height = has_ground_ && ground_height_ <= from_z ? ground_height_ : -std::numeric_limits<double>::infinity();
  if (has_ground_ && ground_height_ > from_z) height = from_z;   // below the ground plane
  // The vertical line through (x, y) in each box's frame: a + t d, t the world z.
  const Eigen::Vector3d origin(x, y, 0.0);
  for (const auto& box : boxes_) {
    if ((origin.head<2>() - box.centre.head<2>()).norm() > box.radius) continue;
    const Eigen::Vector3d a = box.rotation.transpose() * (origin - box.centre);
    const Eigen::Vector3d d = box.rotation.transpose().col(2);
    double t0 = -std::numeric_limits<double>::infinity(), t1 = std::numeric_limits<double>::infinity();
    bool hit = true;
    for (int axis = 0; axis < 3 && hit; ++axis)
      hit = clip_to_slab(a[axis], d[axis], -box.half[axis], box.half[axis], &t0, &t1);
    if (hit && t0 <= from_z) height = std::max(height, std::min(t1, from_z));
  }
  return height;
}

SupportPlane Terrain::sole_support(const Eigen::Vector2d& position, double yaw,
                                   const std::array<double, 4>& rectangle) const {
  constexpr int kAlong = 7, kAcross = 5;
  const double c = std::cos(yaw), s = std::sin(yaw);
  // Samples in the sole's heading frame (u forward, v left), heights world z.
  std::array<Eigen::Vector3d, kAlong * kAcross> samples;
  SupportPlane plane;
  plane.highest = -std::numeric_limits<double>::infinity();
  plane.lowest = std::numeric_limits<double>::infinity();
  int n = 0;
  for (int i = 0; i < kAlong; ++i) {
    for (int j = 0; j < kAcross; ++j) {
      const double u = rectangle[0] + (rectangle[1] - rectangle[0]) * i / (kAlong - 1);
      const double v = rectangle[2] + (rectangle[3] - rectangle[2]) * j / (kAcross - 1);
      const double z = height_below(position.x() + c * u - s * v, position.y() + s * u + c * v,
                                    std::numeric_limits<double>::infinity());
      if (!std::isfinite(z)) continue;
      samples[static_cast<std::size_t>(n++)] = Eigen::Vector3d(u, v, z);
      plane.highest = std::max(plane.highest, z);
      plane.lowest = std::min(plane.lowest, z);
    }
  }
  if (n < 3) return plane;
  plane.found = true;
  if (plane.lowest == plane.highest) {   // a level top: exactly its height, exactly up
    plane.height = plane.lowest;
    return plane;
  }
  // The tilt by least squares, z = h + a u + b v about the samples' mean.
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (int k = 0; k < n; ++k) mean += samples[static_cast<std::size_t>(k)];
  mean /= n;
  Eigen::Matrix2d normal_matrix = Eigen::Matrix2d::Zero();
  Eigen::Vector2d rhs = Eigen::Vector2d::Zero();
  for (int k = 0; k < n; ++k) {
    const Eigen::Vector3d d = samples[static_cast<std::size_t>(k)] - mean;
    normal_matrix += d.head<2>() * d.head<2>().transpose();
    rhs += d.head<2>() * d.z();
  }
  const Eigen::Vector2d slope = normal_matrix.ldlt().solve(rhs);
  // The fitted tilt, raised until no terrain is above it: a rigid sole rests on the highest
  // point; the gap under its lowest point is the unevenness.
  plane.height = -std::numeric_limits<double>::infinity();
  for (int k = 0; k < n; ++k) {
    const Eigen::Vector3d& p = samples[static_cast<std::size_t>(k)];
    plane.height = std::max(plane.height, p.z() - slope.dot(p.head<2>()));
  }
  for (int k = 0; k < n; ++k) {
    const Eigen::Vector3d& p = samples[static_cast<std::size_t>(k)];
    plane.unevenness = std::max(plane.unevenness, plane.height + slope.dot(p.head<2>()) - p.z());
  }
  // Normal of z = h + a u + b v in the world: (-a e_u - b e_v + e_z), normalised.
  plane.normal = Eigen::Vector3d(-slope.x() * c + slope.y() * s, -slope.x() * s - slope.y() * c, 1.0).normalized();
  return plane;
}

}  // namespace foothold::sim
