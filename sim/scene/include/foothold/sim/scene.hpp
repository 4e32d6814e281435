// Terrain scenes: what the simulated robot walks on.
//
// A scene file (XML, see sim/scenes/README.md) lists a ground plane and boxes at any pose;
// ramps and seeded random obstacles are expanded into boxes when the file is read, so the
// terrain the simulator sees is only ever "an optional horizontal plane plus oriented boxes".
// Units: m, rad. Frame: world, z up.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <stdexcept>
#include <string>
#include <vector>

namespace foothold::sim {

/// A malformed scene; the message starts with "file:line: ".
class SceneError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// A solid box of the terrain.
struct TerrainBox {
  std::string name;                      ///< from the file, or generated ("obstacle_3")
  Eigen::Vector3d position = Eigen::Vector3d::Zero();   ///< centre, world, m
  Eigen::Quaterniond orientation = Eigen::Quaterniond::Identity();  ///< box -> world
  Eigen::Vector3d size = Eigen::Vector3d::Ones();       ///< full edge lengths, m
  double friction = 0.8;                 ///< Coulomb coefficient
  int line = 0;                          ///< line of the element that made it (0: in code)
};

struct Scene {
  std::string name;
  std::string source;                    ///< file it was read from
  bool has_ground = false;
  double ground_height = 0.0;            ///< m
  double ground_friction = 0.8;
  std::vector<TerrainBox> boxes;
};

/// What a reader of a scene may change in it without editing the file.
struct SceneOverrides {
  /// >= 0: the seed of every <random_obstacles> (campaigns over seeds); < 0: the file's.
  long long seed = -1;
};

/// Reads a scene file. Throws SceneError("file:line: what; expected what").
Scene load_scene(const std::string& path, const SceneOverrides& overrides = {});
/// Parses scene XML text; `source_name` stands for the file name in messages.
Scene parse_scene(const std::string& xml, const std::string& source_name,
                  const SceneOverrides& overrides = {});

}  // namespace foothold::sim
