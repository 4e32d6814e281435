// The pattern generator's ground model from a terrain scene (foothold::sim::Terrain): what the
// herdt_pattern_generator plugin plans 3D footsteps on (README, "3D footsteps"). Header-only,
// so that the generator's core library does not depend on the scene library.
#pragma once

#include <array>
#include <cmath>

#include "foothold/sim/scene.hpp"
#include "foothold/sim/terrain.hpp"
#include "foothold/walking/pattern_generator.hpp"

namespace foothold::walking {

/// The scene's terrain under the footsteps (3D footsteps): a sole rests on the plane fitted to
/// the terrain under it (its rectangle grown by `margin` on every side, for the landing's
/// error); where an edge runs under it (the plane does not fit within `flatness`) or the
/// plane is steeper than `max_tilt`, it does not rest flat: the step is planned level at the
/// lowest point under it, as the paper lands on unknown ground, and the task stack's landing
/// (section IV-D) finds the rest.
class SceneGround final : public GroundModel {
 public:
  SceneGround(const sim::Scene& scene, const Box2d& right_sole, double margin, double flatness,
              double max_tilt)
      : terrain_(scene),
        right_{right_sole.x_min - margin, right_sole.x_max + margin, right_sole.y_min - margin,
               right_sole.y_max + margin},
        left_{right_[0], right_[1], -right_[3], -right_[2]},
        flatness_(flatness),
        cos_max_tilt_(std::cos(max_tilt)) {}

  bool place(FootPose& sole, Foot foot) const override {
    const sim::SupportPlane plane =
        terrain_.sole_support(sole.position, sole.yaw, foot == Foot::left ? left_ : right_);
    if (!plane.found) return false;   // nothing under the sole: keep the last height
    if (plane.unevenness <= flatness_ && plane.normal.z() >= cos_max_tilt_) {
      sole.z = plane.height;
      sole.normal = plane.normal;
      return true;
    }
    sole.z = plane.lowest;
    sole.normal = Eigen::Vector3d::UnitZ();
    return false;
  }

 private:
  sim::Terrain terrain_;
  std::array<double, 4> right_, left_;
  double flatness_, cos_max_tilt_;
};

}  // namespace foothold::walking
