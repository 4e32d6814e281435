// A foot's sole, defined once for every component that needs it (plant, contact detector,
// task stack): the bottom face of a box in the foot link's frame, read from the link's URDF
// <collision> box, or given as `sole_box` for robots whose feet are meshes.
#pragma once

#include <array>
#include <string>
#include <vector>

#include <Eigen/Core>

namespace foothold::model {

struct SoleBox {
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();   ///< box axes in the foot frame
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();         ///< in the foot frame, m
  Eigen::Vector3d size = Eigen::Vector3d::Zero();           ///< edge lengths along the box axes, m

  /// z of the sole (the box's bottom face) in the foot frame; the box must be axis-aligned.
  double height() const { return centre.z() - 0.5 * size.z(); }
  /// The bottom face's corners (x, y in the foot frame; axis-aligned box), counter-clockwise
  /// seen from above: (x_max, y_max), (x_min, y_max), (x_min, y_min), (x_max, y_min).
  std::array<Eigen::Vector2d, 4> corners() const;
  bool axis_aligned() const { return rotation.isIdentity(1e-9); }
  /// The same sole mirrored in y (the other foot).
  SoleBox mirrored() const;
};

/// The sole of `feet[0]`; `feet[1]` (if any) has its mirror image in y. `sole_box` (6 values:
/// centre x y z, size x y z, m, in the first foot's frame) when given, else the first
/// <collision> box of each foot link in `urdf_path`, which must then be mirror images (to
/// 1 mm). Throws std::invalid_argument naming the file, the link or the parameter.
SoleBox foot_sole(const std::string& urdf_path, const std::vector<std::string>& feet,
                  const std::vector<double>& sole_box);

}  // namespace foothold::model
