// Minimal spatial algebra on fixed-size Eigen types (Featherstone / Pinocchio style).
//
// Conventions used throughout foothold::model:
//  * 6-vectors are stacked [linear; angular] (motion: [v; w], force: [f; n]).
//  * SE3{R, p} maps coordinates from a child frame C to a parent frame P:
//      x_P = R * x_C + p   (R = orientation of C in P, p = origin of C in P).
//  * A Motion/Force is expressed in some frame's axes and about that frame's origin.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace foothold::model {

using Vector6d = Eigen::Matrix<double, 6, 1>;
using Matrix6d = Eigen::Matrix<double, 6, 6>;

inline Eigen::Matrix3d skew(const Eigen::Vector3d& a) {
  Eigen::Matrix3d s;
  s << 0.0, -a.z(), a.y(), a.z(), 0.0, -a.x(), -a.y(), a.x(), 0.0;
  return s;
}

struct Force;

/// Spatial motion vector (twist / spatial acceleration): linear part first.
struct Motion {
  Eigen::Vector3d linear = Eigen::Vector3d::Zero();
  Eigen::Vector3d angular = Eigen::Vector3d::Zero();

  Motion() = default;
  Motion(const Eigen::Vector3d& lin, const Eigen::Vector3d& ang) : linear(lin), angular(ang) {}
  static Motion Zero() { return Motion(); }

  Motion operator+(const Motion& o) const { return {linear + o.linear, angular + o.angular}; }
  Motion operator-(const Motion& o) const { return {linear - o.linear, angular - o.angular}; }
  Motion operator*(double s) const { return {linear * s, angular * s}; }
  Motion& operator+=(const Motion& o) {
    linear += o.linear;
    angular += o.angular;
    return *this;
  }
  /// Motion cross product (this x m), i.e. ad_this(m).
  Motion cross(const Motion& m) const {
    return {angular.cross(m.linear) + linear.cross(m.angular), angular.cross(m.angular)};
  }
  /// Dual cross product (this x* f).
  inline Force cross(const Force& f) const;
  inline double dot(const Force& f) const;
  Vector6d to_vector() const {
    Vector6d r;
    r << linear, angular;
    return r;
  }
};

/// Spatial force vector (wrench): force first, then moment about the frame origin.
struct Force {
  Eigen::Vector3d linear = Eigen::Vector3d::Zero();   // force
  Eigen::Vector3d angular = Eigen::Vector3d::Zero();  // moment
  Force() = default;
  Force(const Eigen::Vector3d& f, const Eigen::Vector3d& n) : linear(f), angular(n) {}
  static Force Zero() { return Force(); }
  Force operator+(const Force& o) const { return {linear + o.linear, angular + o.angular}; }
  Force operator-(const Force& o) const { return {linear - o.linear, angular - o.angular}; }
  Force& operator+=(const Force& o) {
    linear += o.linear;
    angular += o.angular;
    return *this;
  }
  Vector6d to_vector() const {
    Vector6d r;
    r << linear, angular;
    return r;
  }
};

inline Force Motion::cross(const Force& f) const {
  return {angular.cross(f.linear), angular.cross(f.angular) + linear.cross(f.linear)};
}
inline double Motion::dot(const Force& f) const { return linear.dot(f.linear) + angular.dot(f.angular); }

/// Rigid transform from a child frame to a parent frame (see file header).
struct SE3 {
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();
  Eigen::Vector3d translation = Eigen::Vector3d::Zero();

  SE3() = default;
  SE3(const Eigen::Matrix3d& R, const Eigen::Vector3d& p) : rotation(R), translation(p) {}
  static SE3 Identity() { return SE3(); }

  SE3 operator*(const SE3& m) const { return {rotation * m.rotation, rotation * m.translation + translation}; }
  SE3 inverse() const { return {rotation.transpose(), -(rotation.transpose() * translation)}; }

  Eigen::Vector3d act(const Eigen::Vector3d& point) const { return rotation * point + translation; }
  Eigen::Vector3d act_inv(const Eigen::Vector3d& point) const { return rotation.transpose() * (point - translation); }

  /// Express a child-frame motion in the parent frame.
  Motion act(const Motion& m) const {
    const Eigen::Vector3d w = rotation * m.angular;
    return {rotation * m.linear + translation.cross(w), w};
  }
  /// Express a parent-frame motion in the child frame.
  Motion act_inv(const Motion& m) const {
    return {rotation.transpose() * (m.linear - translation.cross(m.angular)), rotation.transpose() * m.angular};
  }
  Force act(const Force& f) const {
    const Eigen::Vector3d force = rotation * f.linear;
    return {force, rotation * f.angular + translation.cross(force)};
  }
  Force act_inv(const Force& f) const {
    return {rotation.transpose() * f.linear, rotation.transpose() * (f.angular - translation.cross(f.linear))};
  }
  Eigen::Matrix4d to_homogeneous() const {
    Eigen::Matrix4d h = Eigen::Matrix4d::Identity();
    h.topLeftCorner<3, 3>() = rotation;
    h.topRightCorner<3, 1>() = translation;
    return h;
  }
};

/// Spatial inertia of a rigid body: mass, centre of mass c and rotational inertia about c,
/// all in the body frame.
struct Inertia {
  double mass = 0.0;
  Eigen::Vector3d com = Eigen::Vector3d::Zero();
  Eigen::Matrix3d inertia_com = Eigen::Matrix3d::Zero();

  Inertia() = default;
  Inertia(double m, const Eigen::Vector3d& c, const Eigen::Matrix3d& I) : mass(m), com(c), inertia_com(I) {}
  static Inertia Zero() { return Inertia(); }

  /// Momentum of the body moving with twist v (same frame).
  Force operator*(const Motion& v) const {
    const Eigen::Vector3d f = mass * (v.linear - com.cross(v.angular));
    return {f, inertia_com * v.angular + com.cross(f)};
  }
  /// Sum of two inertias expressed in the same frame (parallel-axis theorem).
  Inertia& operator+=(const Inertia& o) {
    const double m = mass + o.mass;
    if (m <= 0.0) {
      inertia_com += o.inertia_com;
      return *this;
    }
    const Eigen::Vector3d delta = com - o.com;
    const double reduced_mass = mass * o.mass / m;
    inertia_com += o.inertia_com +
                   reduced_mass * (delta.squaredNorm() * Eigen::Matrix3d::Identity() - delta * delta.transpose());
    com = (mass * com + o.mass * o.com) / m;
    mass = m;
    return *this;
  }
  /// The same inertia expressed in the parent frame of placement M.
  Inertia transformed(const SE3& M) const {
    return {mass, M.act(com), M.rotation * inertia_com * M.rotation.transpose()};
  }
  /// Rotational inertia about the frame origin.
  Eigen::Matrix3d inertia_about_origin() const {
    return inertia_com + mass * (com.squaredNorm() * Eigen::Matrix3d::Identity() - com * com.transpose());
  }
  /// Dense 6x6 matrix for [linear; angular] ordering.
  Matrix6d matrix() const {
    Matrix6d M;
    const Eigen::Matrix3d C = skew(com);
    M.topLeftCorner<3, 3>() = mass * Eigen::Matrix3d::Identity();
    M.topRightCorner<3, 3>() = -mass * C;
    M.bottomLeftCorner<3, 3>() = mass * C;
    M.bottomRightCorner<3, 3>() = inertia_com - mass * C * C;
    return M;
  }
};

/// Rotation exp(axis * angle) for a unit axis.
inline Eigen::Matrix3d axis_angle_rotation(const Eigen::Vector3d& unit_axis, double angle) {
  return Eigen::AngleAxisd(angle, unit_axis).toRotationMatrix();
}

}  // namespace foothold::model
