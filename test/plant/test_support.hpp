// Shared helpers of the plant tests.
#pragma once

#include <string>

#include "foothold/sim/scene.hpp"

namespace foothold::test {

inline std::string source(const std::string& relative) {
  return std::string(FOOTHOLD_SOURCE_DIR) + "/" + relative;
}
inline std::string hrp2_urdf() { return source("sim/robots/hrp2/hrp2.urdf"); }
inline sim::Scene flat_scene() {
  sim::Scene scene;
  scene.has_ground = true;
  return scene;
}

}  // namespace foothold::test
