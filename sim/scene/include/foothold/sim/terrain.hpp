// Point-versus-terrain queries for penalty contact: signed distance, normal and friction of
// the terrain primitive nearest to (or deepest under) a point. No allocation once built.
#pragma once

#include <Eigen/Core>
#include <array>
#include <vector>

#include "foothold/sim/scene.hpp"

namespace foothold::sim {

struct TerrainQuery {
  double distance = 1e9;                 ///< signed, m (< 0: the point is inside the terrain)
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();   ///< unit, world, out of the terrain
  double friction = 0.8;
  int primitive = -1;                    ///< -1: none, 0: ground plane, 1 + i: box i
};

/// The plane a sole standing at some place would rest on (world, m), from the terrain heights
/// under it: Terrain::sole_support.
struct SupportPlane {
  double height = 0.0;                   ///< z of the plane below the sole frame's origin, m
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();   ///< unit, world, up
  /// Largest gap between the plane and the terrain under it, m: 0 on a slope or a flat top;
  /// an edge under the sole (a stair nosing, an obstacle's side) makes it large.
  double unevenness = 0.0;
  /// Highest and lowest terrain heights sampled under the sole, m.
  double highest = 0.0, lowest = 0.0;
  bool found = false;                    ///< false: no terrain under the sole
};

/// An edge of a box's top face: where a sole tilted over an obstacle rests (a sole face
/// against an edge, which contact points on the sole alone cannot see).
struct TerrainEdge {
  Eigen::Vector3d a = Eigen::Vector3d::Zero(), b = Eigen::Vector3d::Zero();   ///< ends, world, m
  double friction = 0.8;
  int primitive = -1;                    ///< 1 + box index, as TerrainQuery::primitive
};

class Terrain {
 public:
  explicit Terrain(const Scene& scene);
  /// The primitive with the smallest signed distance to `point` (world, m).
  TerrainQuery query(const Eigen::Vector3d& point) const;
  /// Height of the highest terrain surface below (x, y) and not above from_z (m; exact: a
  /// vertical ray against each box); the ground height, or -inf when there is nothing under
  /// the point. A point inside a box gives from_z.
  double height_below(double x, double y, double from_z) const;
  /// The plane under a sole at `position` (x, y) heading `yaw` (rad), whose rectangle in its
  /// own frame is [x_min, x_max] x [y_min, y_max] (`rectangle`, m): the terrain heights on a
  /// 7 x 5 grid over it (corners included) give the tilt by least squares, and the plane of
  /// that tilt is raised to the highest of them (no terrain above it). Exact on a plane (the
  /// ground, a ramp, a tilted top larger than the sole). Allocates nothing.
  SupportPlane sole_support(const Eigen::Vector2d& position, double yaw, const std::array<double, 4>& rectangle) const;
  /// The four edges of the top face of every box whose top looks up (its normal within 45
  /// degrees of world z); boxes tipped further have none.
  const std::vector<TerrainEdge>& top_edges() const { return top_edges_; }

 private:
  struct Box {
    Eigen::Matrix3d rotation;            // box -> world
    Eigen::Vector3d centre;
    Eigen::Vector3d half;
    double friction;
    double radius;                       // |half|: the box lies in this sphere about centre
  };
  bool has_ground_;
  double ground_height_;
  double ground_friction_;
  std::vector<Box> boxes_;
  std::vector<TerrainEdge> top_edges_;
};

/// Signed distance of a point to a box given in box coordinates (half extents `half`), with
/// the outward unit normal (box axes): inside, the nearest face that does not look down
/// (`up`: world z in box axes; faces with normal . up < -0.7 are skipped, so a point sunk
/// deep into a thin obstacle is pushed out of its top, not through its bottom); outside,
/// towards the point.
double box_signed_distance(const Eigen::Vector3d& point_in_box, const Eigen::Vector3d& half,
                           Eigen::Vector3d* normal_in_box,
                           const Eigen::Vector3d& up = Eigen::Vector3d::UnitZ());

/// Deepest first touch of a terrain edge under a sole, m: an edge end starts to count only
/// this close to the sole face (6 times what a foot landing at 1 m/s sinks in a 0.5 ms plant
/// step), so an edge met with the side of a foot (a toe kicking an obstacle) is not under its
/// sole. Plant and detector use the same value.
constexpr double kEdgeEntryDepth = 3e-3;

/// The part of the segment a + t d, t in [0, 1], that lies over a face and between two
/// heights, in the face's frame (the face: |x| <= half_x, |y| <= half_y at z = 0): narrows
/// [*t0, *t1] to where also z_min <= z <= z_max; false when nothing is left.
bool clip_segment_over_face(const Eigen::Vector3d& a, const Eigen::Vector3d& d, double half_x, double half_y,
                            double z_min, double z_max, double* t0, double* t1);

/// A rectangular face (a sole's bottom): its frame in the world (x y in the face, z out of it
/// into the solid it bounds) and its half sizes.
struct Face {
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();   ///< face -> world
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();         ///< world, m
  double half_x = 0.0, half_y = 0.0;
};

/// The part of a terrain edge over a face, between heights z_min and z_max along its normal:
/// both ends in the face's frame (z: how far into the solid). A top-face corner ends two
/// edges; `counted[0]` is false when the first end is the edge's own first corner, so that
/// each corner is counted once (by the edge that ends there).
struct EdgeOverFace {
  bool found = false;
  Eigen::Vector3d ends[2] = {Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()};
  bool counted[2] = {true, true};
};
/// How the plant and the detector find terrain edges under a sole.
EdgeOverFace edge_over_face(const TerrainEdge& edge, const Face& face, double z_min, double z_max);

}  // namespace foothold::sim
