#include "foothold/model/sole.hpp"

#include <stdexcept>

#include <Eigen/Geometry>
#include <urdf_model/model.h>
#include <urdf_parser/urdf_parser.h>

namespace foothold::model {

std::array<Eigen::Vector2d, 4> SoleBox::corners() const {
  const double x_min = centre.x() - 0.5 * size.x(), x_max = centre.x() + 0.5 * size.x();
  const double y_min = centre.y() - 0.5 * size.y(), y_max = centre.y() + 0.5 * size.y();
  return {Eigen::Vector2d(x_max, y_max), Eigen::Vector2d(x_min, y_max), Eigen::Vector2d(x_min, y_min),
          Eigen::Vector2d(x_max, y_min)};
}

SoleBox SoleBox::mirrored() const {
  // Reflection y -> -y of the frame: the centre's y flips, the axes are conjugated by it.
  const Eigen::Matrix3d S = Eigen::Vector3d(1, -1, 1).asDiagonal();
  SoleBox out = *this;
  out.centre.y() = -centre.y();
  out.rotation = S * rotation * S;
  return out;
}

namespace {

SoleBox collision_box(const urdf::ModelInterface& urdf, const std::string& path, const std::string& name) {
  const urdf::LinkConstSharedPtr link = urdf.getLink(name);
  if (!link) throw std::invalid_argument(path + ": foot link '" + name + "' is not a link of the robot");
  for (const auto& collision : link->collision_array) {
    if (!collision || !collision->geometry || collision->geometry->type != urdf::Geometry::BOX) continue;
    const auto& box = static_cast<const urdf::Box&>(*collision->geometry);
    const urdf::Rotation& r = collision->origin.rotation;
    SoleBox sole;
    sole.rotation = Eigen::Quaterniond(r.w, r.x, r.y, r.z).toRotationMatrix();
    const urdf::Vector3& p = collision->origin.position;
    sole.centre = Eigen::Vector3d(p.x, p.y, p.z);
    sole.size = Eigen::Vector3d(box.dim.x, box.dim.y, box.dim.z);
    return sole;
  }
  throw std::invalid_argument(path + ": foot link '" + name +
                              "' has no <collision> box (the sole); give a sole_box");
}

}  // namespace

SoleBox foot_sole(const std::string& urdf_path, const std::vector<std::string>& feet,
                  const std::vector<double>& sole_box) {
  if (feet.empty() || feet.size() > 2)
    throw std::invalid_argument("feet: give one or two foot links, not " + std::to_string(feet.size()));
  if (!sole_box.empty()) {
    if (sole_box.size() != 6)
      throw std::invalid_argument("parameter 'sole_box' has " + std::to_string(sole_box.size()) +
                                  " values; expected 6: centre x y z, size x y z (m)");
    SoleBox sole;
    sole.centre = Eigen::Vector3d(sole_box[0], sole_box[1], sole_box[2]);
    sole.size = Eigen::Vector3d(sole_box[3], sole_box[4], sole_box[5]);
    if (!(sole.size.array() > 0.0).all() || !sole.centre.allFinite() || !sole.size.allFinite())
      throw std::invalid_argument("parameter 'sole_box': the sizes must be finite and > 0");
    return sole;
  }
  const urdf::ModelInterfaceSharedPtr urdf = urdf::parseURDFFile(urdf_path);
  if (!urdf) throw std::invalid_argument(urdf_path + ": urdfdom cannot read the collision shapes");
  const SoleBox first = collision_box(*urdf, urdf_path, feet[0]);
  if (feet.size() == 2) {
    const SoleBox second = collision_box(*urdf, urdf_path, feet[1]), mirror = first.mirrored();
    if ((second.centre - mirror.centre).norm() > 1e-3 || (second.size - mirror.size).norm() > 1e-3 ||
        !second.rotation.isApprox(mirror.rotation, 1e-6))
      throw std::invalid_argument(urdf_path + ": the collision boxes of '" + feet[0] + "' and '" + feet[1] +
                                  "' are not mirror images in y (every component mirrors the first "
                                  "sole); give a sole_box");
  }
  return first;
}

}  // namespace foothold::model
