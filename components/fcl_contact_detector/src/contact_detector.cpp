#include "foothold/contacts/contact_detector.hpp"

#include <cmath>
#include <stdexcept>

#include <fcl/narrowphase/collision_object.h>
#include <fcl/narrowphase/detail/primitive_shape_algorithm/sphere_box.h>
#include <fcl/geometry/shape/box.h>
#include <fcl/geometry/shape/sphere.h>

namespace foothold::contacts {

struct ContactDetector::Fcl {
  std::vector<std::unique_ptr<fcl::CollisionObjectd>> terrain;
  std::vector<const fcl::Boxd*> boxes;             // terrain[i]'s shape (every solid is a box)
  std::vector<fcl::ContactPointd> penetration;     // sphereBoxIntersect's output, reused
  fcl::CollisionObjectd* ground = nullptr;        // terrain[0] when the scene has a ground
  double ground_height = 0.0;
  std::unique_ptr<fcl::Sphered> probe;            // the sphere placed at each sole point
  std::vector<fcl::AABBd> bounds;                  // world AABB of each obstacle (static)
};

namespace {
/// The ground plane as a slab 1 m thick and 4 m wide, its top face at the ground height,
/// re-centred under each queried point, so that it is a box like the obstacles (chosen when
/// the queries went through GJK, which lost accuracy on a huge box; the sphere-box routines
/// used now are exact for any size).
constexpr double kGroundThickness = 1.0;
constexpr double kGroundWidth = 4.0;

/// Signed distance from the sphere's surface to the box (< 0: penetration) and the normal out
/// of the box towards the sphere, by FCL's exact sphere-box routines, which its GJK solver
/// uses for a sphere-box distance itself: fcl::distance with signed distances runs EPA once
/// the sphere penetrates, and EPA allocates its polytope at every query.
double sphere_box_distance(const fcl::Sphered& sphere, const fcl::Transform3d& at, const fcl::Boxd& box,
                           const fcl::Transform3d& pose, std::vector<fcl::ContactPointd>& scratch,
                           Eigen::Vector3d& normal) {
  double distance = 0.0;
  fcl::Vector3d on_sphere, on_box;
  if (fcl::detail::sphereBoxDistance(sphere, at, box, pose, &distance, &on_sphere, &on_box)) {
    const Eigen::Vector3d direction = at.translation() - on_box;
    const double length = direction.norm();
    normal = length > 1e-9 ? Eigen::Vector3d(direction / length) : Eigen::Vector3d::UnitZ();
    return distance;
  }
  scratch.clear();   // within its capacity: no allocation
  fcl::detail::sphereBoxIntersect(sphere, at, box, pose, &scratch);
  normal = -scratch.front().normal;   // FCL's normal points from the sphere into the box
  return -scratch.front().penetration_depth;
}

/// Euclidean distance from a point to an axis-aligned box (0 inside).
double distance_to_box(const Eigen::Vector3d& point, const fcl::AABBd& box) {
  const Eigen::Vector3d outside =
      (box.min_ - point).cwiseMax(point - box.max_).cwiseMax(Eigen::Vector3d::Zero());
  return outside.norm();
}
}  // namespace

ContactDetector::ContactDetector(const sim::Scene& scene, std::vector<Foot> feet,
                                 const DetectorSettings& settings)
    : fcl_(std::make_unique<Fcl>()), feet_(std::move(feet)), settings_(settings) {
  if (!(settings_.touch_distance >= 0.0))
    throw std::invalid_argument("contact detector: touch_distance must be >= 0");
  if (!(settings_.release_distance >= settings_.touch_distance))
    throw std::invalid_argument("contact detector: release_distance must be >= touch_distance");
  if (!(settings_.point_radius > 0.0 && settings_.point_radius < 0.01))
    throw std::invalid_argument("contact detector: point_radius must be in (0, 0.01) m");
  std::size_t points = 0;
  for (const auto& foot : feet_) {
    if (foot.sole_points.empty())
      throw std::invalid_argument("contact detector: foot '" + foot.body + "' has no sole point");
    points += foot.sole_points.size();
  }
  if (scene.has_ground) {
    auto slab = std::make_shared<fcl::Boxd>(kGroundWidth, kGroundWidth, kGroundThickness);
    fcl::Transform3d pose = fcl::Transform3d::Identity();
    pose.translation() = Eigen::Vector3d(0, 0, scene.ground_height - kGroundThickness / 2);
    fcl_->terrain.push_back(std::make_unique<fcl::CollisionObjectd>(slab, pose));
    fcl_->boxes.push_back(slab.get());
    fcl_->ground = fcl_->terrain.back().get();
    fcl_->ground_height = scene.ground_height;
  }
  for (const auto& box : scene.boxes) {
    auto shape = std::make_shared<fcl::Boxd>(box.size.x(), box.size.y(), box.size.z());
    fcl::Transform3d pose = fcl::Transform3d::Identity();
    pose.linear() = box.orientation.toRotationMatrix();
    pose.translation() = box.position;
    fcl_->terrain.push_back(std::make_unique<fcl::CollisionObjectd>(shape, pose));
    fcl_->boxes.push_back(shape.get());
  }
  fcl_->penetration.reserve(4);
  for (const auto& solid : fcl_->terrain) {
    solid->computeAABB();
    fcl_->bounds.push_back(solid->getAABB());
  }
  fcl_->probe = std::make_unique<fcl::Sphered>(settings_.point_radius);
  if (!(settings_.edge_depth >= 0.0 && settings_.edge_depth < 0.1))
    throw std::invalid_argument("contact detector: edge_depth must be in [0, 0.1) m");
  for (const auto& foot : feet_) {
    Eigen::Vector3d low = foot.sole_points[0], high = foot.sole_points[0];
    for (const auto& p : foot.sole_points) low = low.cwiseMin(p), high = high.cwiseMax(p);
    soles_.push_back({0.5 * (low + high), 0.5 * (high.x() - low.x()), 0.5 * (high.y() - low.y())});
  }
  if (settings_.edge_contacts) edges_ = sim::Terrain(scene).top_edges();
  touching_edges_.assign(feet_.size() * edges_.size() * 2, 0);
  touching_.assign(points, 0);
  distances_.assign(points, 1e9);
  contacts_.reserve(points + touching_edges_.size());
}

ContactDetector::~ContactDetector() = default;

void ContactDetector::update(const std::vector<Eigen::Isometry3d>& foot_poses) {
  if (foot_poses.size() != feet_.size())
    throw std::invalid_argument("contact detector: " + std::to_string(foot_poses.size()) +
                                " foot poses for " + std::to_string(feet_.size()) + " feet");
  for (std::size_t f = 0; f < foot_poses.size(); ++f)
    if (!foot_poses[f].matrix().allFinite())   // FCL's sphere-box routines assume finite input
      throw std::invalid_argument("contact detector: non-finite pose of foot '" + feet_[f].body + "'");
  contacts_.clear();
  std::size_t index = 0;
  for (std::size_t f = 0; f < feet_.size(); ++f) {
    for (std::size_t p = 0; p < feet_[f].sole_points.size(); ++p, ++index) {
      const Eigen::Vector3d world = foot_poses[f] * feet_[f].sole_points[p];
      fcl::Transform3d at = fcl::Transform3d::Identity();
      at.translation() = world;
      if (fcl_->ground) {
        fcl::Transform3d under = fcl::Transform3d::Identity();
        under.translation() = Eigen::Vector3d(world.x(), world.y(),
                                              fcl_->ground_height - kGroundThickness / 2);
        fcl_->ground->setTransform(under);
      }
      double best = 1e9;
      Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();
      for (std::size_t s = 0; s < fcl_->terrain.size(); ++s) {
        const auto& solid = fcl_->terrain[s];
        // Exact pruning: a solid lies inside its AABB, so from a point outside the AABB the
        // distance to the AABB bounds the distance to the solid from below; a solid that
        // cannot beat the nearest one so far is not queried. (From inside the AABB the solid
        // may be penetrated, to any depth: always queried.) The ground, queried first, leaves
        // few obstacles to query.
        if (solid.get() != fcl_->ground) {
          const double bound = distance_to_box(world, fcl_->bounds[s]);
          if (bound > 0.0 && bound - settings_.point_radius >= best) continue;
        }
        Eigen::Vector3d out;
        const double d = sphere_box_distance(*fcl_->probe, at, *fcl_->boxes[s],
                                             solid->getTransform(), fcl_->penetration, out);
        if (d < best) {
          best = d;
          normal = out;   // out of the terrain, towards the point
        }
      }
      const double distance = best + settings_.point_radius;   // from the point itself
      distances_[index] = distance;
      char& touching = touching_[index];
      touching = touching ? distance <= settings_.release_distance
                          : distance <= settings_.touch_distance;
      if (touching) {
        DetectedContact contact;
        contact.foot = static_cast<int>(f);
        contact.point = static_cast<int>(p);
        contact.position_local = feet_[f].sole_points[p];
        contact.position_world = world;
        contact.normal_world = normal;
        contact.distance = distance;
        contacts_.push_back(contact);
      }
    }
    add_edge_contacts(static_cast<int>(f), foot_poses[f]);
  }
}

void ContactDetector::add_edge_contacts(int f, const Eigen::Isometry3d& foot_pose) {
  const SoleFace& sole = soles_[static_cast<std::size_t>(f)];
  const Eigen::Matrix3d& R = foot_pose.linear();
  sim::Face face;
  face.rotation = R;
  face.centre = foot_pose * sole.centre;
  face.half_x = sole.half_x;
  face.half_y = sole.half_y;
  for (std::size_t e = 0; e < edges_.size(); ++e) {
    char* touching = &touching_edges_[(static_cast<std::size_t>(f) * edges_.size() + e) * 2];
    const sim::EdgeOverFace over =
        sim::edge_over_face(edges_[e], face, -settings_.release_distance, settings_.edge_depth);
    for (int k = 0; k < 2; ++k) {
      if (!over.found || !over.counted[k]) {
        touching[k] = 0;
        continue;
      }
      const Eigen::Vector3d& q = over.ends[k];
      const double distance = -q.z();   // the edge's height below the sole
      // As in the plant, a new end only near the face (not an edge met with the foot's side).
      touching[k] = touching[k] ? distance <= settings_.release_distance
                                : distance <= settings_.touch_distance && distance >= -sim::kEdgeEntryDepth;
      if (!touching[k]) continue;
      DetectedContact contact;
      contact.foot = f;
      contact.point = -1;
      contact.position_local = sole.centre + Eigen::Vector3d(q.x(), q.y(), 0.0);
      contact.position_world = foot_pose * contact.position_local;
      contact.normal_world = R.col(2);
      contact.distance = distance;
      contacts_.push_back(contact);
    }
  }
}

int ContactDetector::touching(int foot) const {
  int count = 0;
  for (const auto& c : contacts_) count += c.foot == foot;
  return count;
}

void ContactDetector::set_touching(const std::vector<char>& points,
                                   const std::vector<char>& edge_ends) {
  if (points.size() != touching_.size() || edge_ends.size() != touching_edges_.size())
    throw std::invalid_argument("touching state of " + std::to_string(points.size()) +
                                " points and " + std::to_string(edge_ends.size()) +
                                " edge ends, this detector has " +
                                std::to_string(touching_.size()) + " and " +
                                std::to_string(touching_edges_.size()));
  touching_ = points;
  touching_edges_ = edge_ends;
}

}  // namespace foothold::contacts
