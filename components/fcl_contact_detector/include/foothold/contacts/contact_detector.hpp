// The contact detector of section IV-D: which sole points of a foot touch the terrain, found
// with FCL distance queries of the sole geometry against the scene's terrain.
//
// Each sole point is a tiny FCL sphere (radius `point_radius`) placed at the point; its signed
// distance to every terrain solid (the ground as a thick slab, the scene's boxes) comes from
// FCL's exact sphere-box routines (fcl::detail::sphereBoxDistance, and sphereBoxIntersect for
// the depth when the sphere penetrates; fcl::distance's EPA allocated at every penetrating
// query). A point TOUCHES when its distance
// drops to `touch_distance` or below, and stays touching until the distance exceeds
// `release_distance` (hysteresis: a foot resting on the ground with a little compliance does
// not chatter).
//
// Terrain edges (settings.edge_contacts, for a plant that has them too). A sole tilted over
// an obstacle rests on the obstacle's edge, between the points; the points alone would see it
// only once the edge had cut into the sole. So each edge of a box's top face
// (sim::Terrain::top_edges) is found over the rectangle spanned by the sole points, from
// `release_distance` below the sole to `edge_depth` into it (sim::edge_over_face, as in the
// plant); each end of that part is a contact point on the sole at the edge, its distance the
// edge's height below the sole, with the same touch/release hysteresis. As in the plant, an
// end starts touching only within sim::kEdgeEntryDepth inside the sole, and a corner of a top
// face is reported once.
// Units: m; frames: world (z up) and each foot's frame.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "foothold/sim/scene.hpp"
#include "foothold/sim/terrain.hpp"

namespace foothold::contacts {

/// A foot and the points of its sole, in the foot frame.
struct Foot {
  std::string body;                         ///< link name (reported with the contacts)
  std::vector<Eigen::Vector3d> sole_points; ///< foot frame, m
};

struct DetectorSettings {
  double touch_distance = 0.002;    ///< m: at or below, a point touches
  double release_distance = 0.005;  ///< m: above, a touching point is released (>= touch)
  double point_radius = 1e-4;       ///< m: radius of the FCL sphere of a point (subtracted)
  bool edge_contacts = true;        ///< also report terrain edges under the soles
  double edge_depth = 0.01;         ///< m: a terrain edge counts up to this far into the sole
};

struct DetectedContact {
  int foot = 0;                     ///< index in the feet given to the detector
  int point = 0;                    ///< index in that foot's sole_points; -1: on a terrain edge
  Eigen::Vector3d position_local = Eigen::Vector3d::Zero();   ///< foot frame
  Eigen::Vector3d position_world = Eigen::Vector3d::Zero();
  Eigen::Vector3d normal_world = Eigen::Vector3d::UnitZ();    ///< terrain normal, unit
  double distance = 0.0;            ///< signed, m (< 0: penetration)
};

class ContactDetector {
 public:
  /// Throws std::invalid_argument on bad settings (names the field) or an empty foot.
  ContactDetector(const sim::Scene& scene, std::vector<Foot> feet,
                  const DetectorSettings& settings = {});
  ~ContactDetector();
  ContactDetector(const ContactDetector&) = delete;
  ContactDetector& operator=(const ContactDetector&) = delete;

  /// Queries every sole point at the given foot placements (foot frame -> world, one per
  /// foot) and updates the touching set.
  void update(const std::vector<Eigen::Isometry3d>& foot_poses);

  /// The touching points after the last update, foot by foot, point by point.
  const std::vector<DetectedContact>& contacts() const { return contacts_; }
  /// Signed distance of every point after the last update (foot-major), m.
  const std::vector<double>& distances() const { return distances_; }
  const std::vector<Foot>& feet() const { return feet_; }
  /// Number of points of `foot` touching after the last update.
  int touching(int foot) const;

  /// What the next update depends on besides the poses: which points and edge ends touched
  /// (the hysteresis), one flag each. Handed to a replacement at a runtime swap.
  const std::vector<char>& touching_points() const { return touching_; }
  const std::vector<char>& touching_edge_ends() const { return touching_edges_; }
  /// Sets them (sizes must match this detector's; throws std::invalid_argument otherwise).
  void set_touching(const std::vector<char>& points, const std::vector<char>& edge_ends);

 private:
  void add_edge_contacts(int foot, const Eigen::Isometry3d& foot_pose);
  struct Fcl;
  std::unique_ptr<Fcl> fcl_;
  std::vector<Foot> feet_;
  DetectorSettings settings_;
  // The sole face of each foot: the rectangle of its points, in the foot frame.
  struct SoleFace {
    Eigen::Vector3d centre;
    double half_x, half_y;
  };
  std::vector<SoleFace> soles_;
  std::vector<sim::TerrainEdge> edges_;
  std::vector<char> touching_edges_;   // per foot, edge, end
  std::vector<char> touching_;      // per point (foot-major)
  std::vector<double> distances_;
  std::vector<DetectedContact> contacts_;
};

}  // namespace foothold::contacts
