// Scene file reader. Every error names file:line and what was expected.
#include "foothold/sim/scene.hpp"

#include <tinyxml2.h>

#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <fstream>
#include <random>
#include <set>
#include <sstream>

namespace foothold::sim {
namespace {

class Reader {
 public:
  explicit Reader(std::string source) : source_(std::move(source)) {}

  [[noreturn]] void fail(const tinyxml2::XMLElement* element, const std::string& what) const {
    throw SceneError(source_ + ":" + std::to_string(element ? element->GetLineNum() : 0) + ": " +
                     what);
  }

  /// Rejects attributes not in `allowed` (typos must not be silently ignored).
  void check_attributes(const tinyxml2::XMLElement* element,
                        const std::set<std::string>& allowed) const {
    for (const auto* a = element->FirstAttribute(); a; a = a->Next()) {
      if (!allowed.count(a->Name())) {
        std::string list;
        for (const auto& name : allowed) list += (list.empty() ? "" : ", ") + name;
        fail(element, std::string("unknown attribute '") + a->Name() + "' of <" +
                          element->Name() + ">; expected one of: " + list);
      }
    }
  }

  std::vector<double> numbers(const tinyxml2::XMLElement* element, const char* name,
                              std::size_t count) const {
    const char* text = element->Attribute(name);
    if (!text) fail(element, std::string("<") + element->Name() + "> needs attribute '" + name + "'");
    std::vector<double> values;
    const char* p = text;
    while (true) {
      while (*p == ' ' || *p == '\t' || *p == '\n' || *p == '\r') ++p;
      if (!*p) break;
      char* end = nullptr;
      const double v = std::strtod(p, &end);
      if (end == p || !std::isfinite(v))
        fail(element, std::string("attribute '") + name + "' = \"" + text + "\": expected " +
                          std::to_string(count) + " finite number(s)");
      values.push_back(v);
      p = end;
    }
    if (values.size() != count)
      fail(element, std::string("attribute '") + name + "' = \"" + text + "\" has " +
                        std::to_string(values.size()) + " number(s); expected " +
                        std::to_string(count));
    return values;
  }

  double number(const tinyxml2::XMLElement* element, const char* name) const {
    return numbers(element, name, 1)[0];
  }
  double number_or(const tinyxml2::XMLElement* element, const char* name, double fallback) const {
    return element->Attribute(name) ? number(element, name) : fallback;
  }

  void require(bool condition, const tinyxml2::XMLElement* element, const std::string& what) const {
    if (!condition) fail(element, what);
  }

  double friction(const tinyxml2::XMLElement* element, double fallback) const {
    const double mu = number_or(element, "friction", fallback);
    require(mu >= 0.0 && mu <= 10.0, element, "friction " + std::to_string(mu) +
                                                  " out of range; expected 0 to 10");
    return mu;
  }

  Eigen::Vector3d positive_size(const tinyxml2::XMLElement* element, const char* name) const {
    const auto v = numbers(element, name, 3);
    require(v[0] > 0 && v[1] > 0 && v[2] > 0, element,
            std::string("attribute '") + name + "': every edge length must be > 0");
    return {v[0], v[1], v[2]};
  }

 private:
  std::string source_;
};

/// URDF convention: R = Rz(yaw) Ry(pitch) Rx(roll).
Eigen::Quaterniond from_rpy(double roll, double pitch, double yaw) {
  return Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) *
         Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitY()) *
         Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitX());
}

/// Uniform in [0, 1) from 53 random bits: the same sequence on every standard library
/// (std::uniform_real_distribution is implementation-defined).
double unit_uniform(std::mt19937_64& generator) {
  return static_cast<double>(generator() >> 11) * (1.0 / 9007199254740992.0);
}

struct RandomObstacles {
  const tinyxml2::XMLElement* element;
  std::int64_t count;
  double area[4];      // x_min y_min x_max y_max
  double footprint[2]; // edge length range, m
  double height[2];    // m
  std::uint64_t seed;
  double friction;
  std::string prefix;
  bool tilted;
  double tilt[2];      // |roll| and |pitch| range of the tops, rad
};

}  // namespace

Scene parse_scene(const std::string& xml, const std::string& source_name,
                  const SceneOverrides& overrides) {
  Reader r(source_name);
  tinyxml2::XMLDocument document;
  if (document.Parse(xml.c_str(), xml.size()) != tinyxml2::XML_SUCCESS)
    throw SceneError(source_name + ":" + std::to_string(document.ErrorLineNum()) +
                     ": malformed XML: " + document.ErrorStr());
  const tinyxml2::XMLElement* root = document.RootElement();
  if (!root || std::string(root->Name()) != "scene")
    r.fail(root, std::string("root element is <") + (root ? root->Name() : "") +
                     ">; expected <scene>");
  r.check_attributes(root, {"name"});
  Scene scene;
  scene.source = source_name;
  scene.name = root->Attribute("name") ? root->Attribute("name") : "";
  std::vector<RandomObstacles> random;
  std::set<std::string> names;
  auto unique_name = [&](const tinyxml2::XMLElement* e, const std::string& fallback) {
    const std::string name = e->Attribute("name") ? e->Attribute("name") : fallback;
    r.require(names.insert(name).second, e, "duplicate name '" + name + "'");
    return name;
  };

  for (const auto* e = root->FirstChildElement(); e; e = e->NextSiblingElement()) {
    const std::string kind = e->Name();
    if (kind == "ground") {
      r.check_attributes(e, {"height", "friction"});
      r.require(!scene.has_ground, e, "second <ground>; a scene has at most one ground plane");
      scene.has_ground = true;
      scene.ground_height = r.number_or(e, "height", 0.0);
      scene.ground_friction = r.friction(e, 0.8);
    } else if (kind == "box") {
      r.check_attributes(e, {"name", "position", "size", "rpy", "quaternion", "friction"});
      TerrainBox box;
      box.line = e->GetLineNum();
      box.name = unique_name(e, "box_" + std::to_string(scene.boxes.size()));
      const auto p = r.numbers(e, "position", 3);
      box.position = {p[0], p[1], p[2]};
      box.size = r.positive_size(e, "size");
      r.require(!(e->Attribute("rpy") && e->Attribute("quaternion")), e,
                "give either 'rpy' or 'quaternion', not both");
      if (e->Attribute("rpy")) {
        const auto a = r.numbers(e, "rpy", 3);
        box.orientation = from_rpy(a[0], a[1], a[2]);
      } else if (e->Attribute("quaternion")) {
        const auto w = r.numbers(e, "quaternion", 4);
        const Eigen::Quaterniond q(w[0], w[1], w[2], w[3]);
        r.require(q.norm() > 1e-9, e, "quaternion (w x y z) must not be zero");
        box.orientation = q.normalized();
      }
      box.friction = r.friction(e, 0.8);
      scene.boxes.push_back(box);
    } else if (kind == "ramp") {
      // A slab whose top face starts at `start` (middle of its lower edge) and rises along
      // the heading `yaw` by `slope` radians over `length` (measured along the slope).
      r.check_attributes(e, {"name", "start", "yaw", "length", "width", "slope", "thickness",
                             "friction"});
      TerrainBox box;
      box.line = e->GetLineNum();
      box.name = unique_name(e, "ramp_" + std::to_string(scene.boxes.size()));
      const auto s = r.numbers(e, "start", 3);
      const double yaw = r.number_or(e, "yaw", 0.0);
      const double length = r.number(e, "length"), width = r.number(e, "width");
      const double slope = r.number(e, "slope");
      const double thickness = r.number_or(e, "thickness", 0.05);
      r.require(length > 0 && width > 0 && thickness > 0, e,
                "length, width and thickness must be > 0");
      r.require(std::abs(slope) < 1.2, e, "slope must be within +-1.2 rad");
      box.orientation = from_rpy(0.0, -slope, yaw);   // pitch -slope: +x rises
      box.size = {length, width, thickness};
      box.position = Eigen::Vector3d(s[0], s[1], s[2]) +
                     box.orientation * Eigen::Vector3d(length / 2, 0, -thickness / 2);
      box.friction = r.friction(e, 0.8);
      scene.boxes.push_back(box);
    } else if (kind == "random_obstacles") {
      r.check_attributes(e, {"name", "count", "area", "footprint", "height", "seed", "friction", "tilt"});
      RandomObstacles spec{};
      spec.element = e;
      spec.prefix = unique_name(e, "obstacle");
      const double count = r.number(e, "count");
      r.require(count >= 0 && count <= 1000 && count == std::floor(count), e,
                "count must be a whole number from 0 to 1000");
      spec.count = static_cast<std::int64_t>(count);
      const auto area = r.numbers(e, "area", 4);
      r.require(area[0] < area[2] && area[1] < area[3], e,
                "area is \"x_min y_min x_max y_max\" with min < max");
      const auto foot = r.numbers(e, "footprint", 2);
      r.require(foot[0] > 0 && foot[0] <= foot[1], e,
                "footprint is \"min max\" edge length with 0 < min <= max");
      const auto height = r.numbers(e, "height", 2);
      r.require(height[0] > 0 && height[0] <= height[1], e,
                "height is \"min max\" with 0 < min <= max");
      const double seed = r.number(e, "seed");
      r.require(seed >= 0 && seed == std::floor(seed) && seed < 9e15, e,
                "seed must be a whole number >= 0");
      for (int i = 0; i < 4; ++i) spec.area[i] = area[static_cast<std::size_t>(i)];
      spec.footprint[0] = foot[0];
      spec.footprint[1] = foot[1];
      spec.height[0] = height[0];
      spec.height[1] = height[1];
      spec.seed = overrides.seed >= 0 ? static_cast<std::uint64_t>(overrides.seed)
                                      : static_cast<std::uint64_t>(seed);
      spec.friction = r.friction(e, 0.8);
      spec.tilted = e->Attribute("tilt") != nullptr;
      if (spec.tilted) {
        const auto tilt = r.numbers(e, "tilt", 2);
        r.require(tilt[0] >= 0 && tilt[0] <= tilt[1] && tilt[1] < 0.5, e,
                  "tilt is \"min max\" rad with 0 <= min <= max < 0.5");
        spec.tilt[0] = tilt[0];
        spec.tilt[1] = tilt[1];
      }
      random.push_back(spec);
    } else {
      r.fail(e, "unknown element <" + kind +
                    ">; expected <ground>, <box>, <ramp> or <random_obstacles>");
    }
    r.require(!e->FirstChildElement(), e->FirstChildElement(),
              std::string("<") + e->Name() + "> takes no child elements");
  }

  // Random obstacles rest on the ground plane (z = 0 when the scene has none).
  for (const auto& spec : random) {
    std::mt19937_64 generator(spec.seed);
    auto uniform = [&generator](double lo, double hi) { return lo + (hi - lo) * unit_uniform(generator); };
    // Tilts come from a stream of their own, so that a seed keeps its course when tilted.
    std::mt19937_64 tilt_generator(spec.seed ^ 0x7469'6c74'5f74'6f70ull);
    auto tilt_uniform = [&tilt_generator](double lo, double hi) {
      return lo + (hi - lo) * unit_uniform(tilt_generator);
    };
    for (std::int64_t i = 0; i < spec.count; ++i) {
      TerrainBox box;
      box.line = spec.element->GetLineNum();
      box.name = spec.prefix + "_" + std::to_string(i);
      const double x = uniform(spec.area[0], spec.area[2]);
      const double y = uniform(spec.area[1], spec.area[3]);
      const double sx = uniform(spec.footprint[0], spec.footprint[1]);
      const double sy = uniform(spec.footprint[0], spec.footprint[1]);
      const double h = uniform(spec.height[0], spec.height[1]);
      const double yaw = uniform(-M_PI, M_PI);
      box.size = {sx, sy, h};
      box.position = {x, y, scene.ground_height + h / 2};
      box.orientation = from_rpy(0, 0, yaw);
      if (spec.tilted) {
        const double roll = tilt_uniform(spec.tilt[0], spec.tilt[1]) * (tilt_uniform(0, 1) < 0.5 ? -1 : 1);
        const double pitch = tilt_uniform(spec.tilt[0], spec.tilt[1]) * (tilt_uniform(0, 1) < 0.5 ? -1 : 1);
        box.orientation = from_rpy(roll, pitch, yaw);
        // The top's centre stays h above the ground; the box reaches below the ground under
        // its whole top (the part under the ground is hidden by it).
        const double depth = sx * std::abs(std::sin(pitch)) + sy * std::abs(std::sin(roll)) + 0.01;
        box.size.z() = h + depth;
        const Eigen::Vector3d top(x, y, scene.ground_height + h);
        box.position = top - box.orientation * Eigen::Vector3d(0, 0, box.size.z() / 2);
      }
      box.friction = spec.friction;
      scene.boxes.push_back(box);
    }
  }
  return scene;
}

Scene load_scene(const std::string& path, const SceneOverrides& overrides) {
  std::ifstream in(path);
  if (!in) throw SceneError(path + ":0: cannot open the scene file");
  std::stringstream text;
  text << in.rdbuf();
  return parse_scene(text.str(), path, overrides);
}

}  // namespace foothold::sim
