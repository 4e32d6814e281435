#include "foothold/sim/terrain.hpp"

#include <cmath>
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

Terrain::Terrain(const Scene& scene)
    : has_ground_(scene.has_ground),
      ground_height_(scene.ground_height),
      ground_friction_(scene.ground_friction) {
  boxes_.reserve(scene.boxes.size());
  for (const auto& b : scene.boxes)
    boxes_.push_back({b.orientation.normalized().toRotationMatrix(), b.position, b.size / 2, b.friction,
                      (b.size / 2).norm()});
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
  double height = has_ground_ ? ground_height_ : -std::numeric_limits<double>::infinity();
  // March down from `from_z` in 1 mm steps to the first solid, then bisect the last step
  // (exact to 1e-12 m: the plant places feet on box tops with it).
  for (double z = from_z; z > height; z -= 1e-3) {
    if (query({x, y, z}).distance > 0.0) continue;
    double inside = z, outside = z + 1e-3;
    while (outside - inside > 1e-12) {
      const double mid = 0.5 * (inside + outside);
      (query({x, y, mid}).distance > 0.0 ? outside : inside) = mid;
    }
    return inside;
  }
  return height;
}

}  // namespace foothold::sim
