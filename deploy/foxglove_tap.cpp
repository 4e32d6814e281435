// Foxglove's scene topics in a recording (see foxglove_tap.hpp).
#include "foxglove_tap.hpp"

#include <fastcdr/Cdr.h>
#include <fastcdr/FastBuffer.h>
#include <urdf_parser/urdf_parser.h>

#include <cmath>
#include <optional>
#include <set>
#include <cstring>
#include <fstream>
#include <sstream>

#include <foothold_msgs/contact.h>
#include <foothold_msgs/robot.h>

#include "foothold/model/robot_description.hpp"
#include "foothold/model/robot_model.hpp"
#include "foothold/runtime/recording.hpp"
#include "foothold/sim/scene.hpp"

namespace foothold::tools {
namespace {

// The Foxglove message types we write, in OMG IDL, from the field lists of Foxglove's
// published schema documentation (names and types are what Foxglove's panels read; the
// decoder uses this text, so the bytes below follow it).
const char* const kFoxgloveIdl = R"idl(module foxglove {
struct Time { unsigned long sec; unsigned long nsec; };
struct Duration { long sec; unsigned long nsec; };
struct Vector3 { double x; double y; double z; };
struct Point3 { double x; double y; double z; };
struct Quaternion { double x; double y; double z; double w; };
struct Pose { Vector3 position; Quaternion orientation; };
struct Color { double r; double g; double b; double a; };
struct KeyValuePair { string key; string value; };
struct FrameTransform {
  Time timestamp;
  string parent_frame_id;
  string child_frame_id;
  Vector3 translation;
  Quaternion rotation;
};
struct FrameTransforms { sequence<FrameTransform> transforms; };
enum SceneEntityDeletionType { MATCHING_ID, ALL };
struct SceneEntityDeletion { Time timestamp; SceneEntityDeletionType type; string id; };
struct ArrowPrimitive {
  Pose pose; double shaft_length; double shaft_diameter; double head_length;
  double head_diameter; Color color;
};
struct CubePrimitive { Pose pose; Vector3 size; Color color; };
struct SpherePrimitive { Pose pose; Vector3 size; Color color; };
struct CylinderPrimitive { Pose pose; Vector3 size; double bottom_scale; double top_scale; Color color; };
enum LineType { LINE_STRIP, LINE_LOOP, LINE_LIST };
struct LinePrimitive {
  LineType type; Pose pose; double thickness; boolean scale_invariant;
  sequence<Point3> points; Color color; sequence<Color> colors; sequence<unsigned long> indices;
};
struct TriangleListPrimitive {
  Pose pose; sequence<Point3> points; Color color; sequence<Color> colors;
  sequence<unsigned long> indices;
};
struct TextPrimitive {
  Pose pose; boolean billboard; double font_size; boolean scale_invariant; Color color; string text;
};
struct ModelPrimitive {
  Pose pose; Vector3 scale; Color color; boolean override_color; string url; string media_type;
  sequence<octet> data;
};
struct SceneEntity {
  Time timestamp; string frame_id; string id; Duration lifetime; boolean frame_locked;
  sequence<KeyValuePair> metadata; sequence<ArrowPrimitive> arrows; sequence<CubePrimitive> cubes;
  sequence<SpherePrimitive> spheres; sequence<CylinderPrimitive> cylinders;
  sequence<LinePrimitive> lines; sequence<TriangleListPrimitive> triangles;
  sequence<TextPrimitive> texts; sequence<ModelPrimitive> models;
};
struct SceneUpdate { sequence<SceneEntityDeletion> deletions; sequence<SceneEntity> entities; };
};
)idl";

/// Plain CDR (XCDR1), little endian, with its encapsulation: alignment counts from the byte
/// after the 4-byte header, as Fast CDR and the omgidl decoders do.
class CdrWriter {
 public:
  CdrWriter() { bytes_.assign({0, 1, 0, 0}); }
  void u32(std::uint32_t v) { align(4); put(&v, 4); }
  void i32(std::int32_t v) { align(4); put(&v, 4); }
  void f64(double v) { align(8); put(&v, 8); }
  void boolean(bool v) { bytes_.push_back(v ? 1 : 0); }
  void string(const std::string& s) {
    u32(static_cast<std::uint32_t>(s.size() + 1));
    put(s.data(), s.size());
    bytes_.push_back(0);
  }
  void time(std::uint64_t ns) { u32(static_cast<std::uint32_t>(ns / 1000000000u)); u32(static_cast<std::uint32_t>(ns % 1000000000u)); }
  void vector3(const Eigen::Vector3d& v) { f64(v.x()); f64(v.y()); f64(v.z()); }
  void quaternion(const Eigen::Quaterniond& q) { f64(q.x()); f64(q.y()); f64(q.z()); f64(q.w()); }
  void pose(const Eigen::Vector3d& p, const Eigen::Quaterniond& q) { vector3(p); quaternion(q); }
  void color(double r, double g, double b, double a) { f64(r); f64(g); f64(b); f64(a); }
  const std::vector<std::uint8_t>& bytes() const { return bytes_; }

 private:
  void align(std::size_t n) { while ((bytes_.size() - 4) % n) bytes_.push_back(0); }
  void put(const void* p, std::size_t n) {
    const auto* c = static_cast<const std::uint8_t*>(p);
    bytes_.insert(bytes_.end(), c, c + n);
  }
  std::vector<std::uint8_t> bytes_;
};

struct Cube { Eigen::Vector3d position, size; Eigen::Quaterniond orientation; double r, g, b, a; };
struct Sphere { Eigen::Vector3d position; double diameter; double r, g, b, a; };
struct Cylinder { Eigen::Vector3d position; Eigen::Quaterniond orientation; double diameter, length; double r, g, b, a; };
struct Arrow { Eigen::Vector3d position; Eigen::Quaterniond orientation; double length; };

/// One SceneEntity with the primitives we use (the other lists empty).
void entity(CdrWriter& w, std::uint64_t time, const std::string& frame, const std::string& id,
            bool frame_locked, const std::vector<Arrow>& arrows, const std::vector<Cube>& cubes,
            const std::vector<Sphere>& spheres, const std::vector<Cylinder>& cylinders) {
  w.time(time);
  w.string(frame);
  w.string(id);
  w.i32(0);   // lifetime: until replaced
  w.u32(0);
  w.boolean(frame_locked);
  w.u32(0);   // metadata
  w.u32(static_cast<std::uint32_t>(arrows.size()));
  for (const auto& a : arrows) {
    w.pose(a.position, a.orientation);
    w.f64(a.length * 0.8);
    w.f64(0.01);
    w.f64(a.length * 0.2);
    w.f64(0.025);
    w.color(0.1, 0.7, 0.2, 1.0);
  }
  w.u32(static_cast<std::uint32_t>(cubes.size()));
  for (const auto& c : cubes) {
    w.pose(c.position, c.orientation);
    w.vector3(c.size);
    w.color(c.r, c.g, c.b, c.a);
  }
  w.u32(static_cast<std::uint32_t>(spheres.size()));
  for (const auto& s : spheres) {
    w.pose(s.position, Eigen::Quaterniond::Identity());
    w.vector3(Eigen::Vector3d::Constant(s.diameter));
    w.color(s.r, s.g, s.b, s.a);
  }
  w.u32(static_cast<std::uint32_t>(cylinders.size()));
  for (const auto& c : cylinders) {
    w.pose(c.position, c.orientation);
    w.vector3(Eigen::Vector3d(c.diameter, c.diameter, c.length));
    w.f64(1.0);
    w.f64(1.0);
    w.color(c.r, c.g, c.b, c.a);
  }
  for (int empty = 0; empty < 4; ++empty) w.u32(0);   // lines, triangles, texts, models
}

std::string read_text(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error("cannot read '" + path + "'");
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

template <class T>
bool decode(const mcap::MessageView& m, T& into) {
  try {
    eprosima::fastcdr::FastBuffer buffer(reinterpret_cast<char*>(const_cast<std::uint8_t*>(m.data)), m.size);
    eprosima::fastcdr::Cdr cdr(buffer, eprosima::fastcdr::Cdr::DEFAULT_ENDIAN, eprosima::fastcdr::Cdr::DDS_CDR);
    cdr.read_encapsulation();
    into.deserialize(cdr);
    return true;
  } catch (...) {
    return false;   // a sample this tap cannot read is left out of the derived channels
  }
}

class FoxgloveTap final : public runtime::RecordingTap {
 public:
  FoxgloveTap(mcap::Writer& writer, const std::string& urdf, const std::string& urdf_name,
              std::optional<sim::Scene> scene, std::uint16_t robot_state, int contacts)
      : model_(model::RobotModel::from_urdf_string(urdf, urdf_name)), data_(model::make_data(model_)),
        scene_(std::move(scene)), robot_state_(robot_state), contacts_(contacts) {
    const auto schema_tf = writer.add_schema("foxglove::FrameTransforms", "omgidl", kFoxgloveIdl);
    const auto schema_scene = writer.add_schema("foxglove::SceneUpdate", "omgidl", kFoxgloveIdl);
    // Marked as derived: they depend on which samples this process records (record diff
    // compares the run's own samples only).
    tf_channel_ = writer.add_channel(schema_tf, "tf", "cdr", {{runtime::kDerivedChannel, "robot_state"}});
    scene_channel_ = writer.add_channel(schema_scene, "scene", "cdr",
                                        {{runtime::kDerivedChannel, "robot_state, ContactSet"}});
    for (int f = 0; f < model_.nframes(); ++f)
      if (model_.frames()[static_cast<std::size_t>(f)].type == model::FrameType::Link) links_.push_back(f);
    // The links' visuals, each in its link's frame (urdfdom: the same parser as the model).
    const urdf::ModelInterfaceSharedPtr parsed = urdf::parseURDF(urdf);
    if (!parsed) return;
    for (const auto& [name, link] : parsed->links_) {
      LinkVisuals visuals{name, {}, {}, {}};
      for (const auto& visual : link->visual_array) {
        if (!visual || !visual->geometry) continue;
        const auto& o = visual->origin;
        const Eigen::Vector3d p(o.position.x, o.position.y, o.position.z);
        const Eigen::Quaterniond q(o.rotation.w, o.rotation.x, o.rotation.y, o.rotation.z);
        const double r = 1.0, g = 0.55, b = 0.1, a = 1.0;
        switch (visual->geometry->type) {
          case urdf::Geometry::BOX: {
            const auto& box = static_cast<const urdf::Box&>(*visual->geometry);
            visuals.cubes.push_back({p, Eigen::Vector3d(box.dim.x, box.dim.y, box.dim.z), q, r, g, b, a});
            break;
          }
          case urdf::Geometry::SPHERE:
            visuals.spheres.push_back({p, 2 * static_cast<const urdf::Sphere&>(*visual->geometry).radius, r, g, b, a});
            break;
          case urdf::Geometry::CYLINDER: {
            const auto& c = static_cast<const urdf::Cylinder&>(*visual->geometry);
            visuals.cylinders.push_back({p, q, 2 * c.radius, c.length, r, g, b, a});
            break;
          }
          default:
            break;   // meshes: not drawn (no mesh file in the recording)
        }
      }
      if (!visuals.cubes.empty() || !visuals.spheres.empty() || !visuals.cylinders.empty())
        link_visuals_.push_back(std::move(visuals));
    }
  }

  void on_message(mcap::Writer& writer, const mcap::MessageView& m) override {
    if (contacts_ >= 0 && m.channel_id == contacts_) {
      msg::ContactSet set;
      if (decode(m, set)) {
        contact_points_.clear();
        for (const auto& p : set.points())
          contact_points_.push_back({Eigen::Vector3d(p.position_world()[0], p.position_world()[1], p.position_world()[2]),
                                     0.015, 1.0, 0.85, 0.1, 1.0});
      }
      return;
    }
    if (m.channel_id != robot_state_) return;
    if (m.log_time < next_time_) return;
    next_time_ = m.log_time + kIntervalNs;
    msg::RobotState state;
    if (!decode(m, state) || static_cast<int>(state.joint_position().size()) != model_.nj()) return;
    Eigen::VectorXd q(model_.nq());
    const auto& base = state.base_pose();
    q.head<3>() = Eigen::Vector3d(base.position()[0], base.position()[1], base.position()[2]);
    // q stores the base quaternion (x, y, z, w); the message stores (w, x, y, z).
    q.segment<4>(3) << base.orientation()[1], base.orientation()[2], base.orientation()[3], base.orientation()[0];
    for (int j = 0; j < model_.nj(); ++j) q[7 + j] = state.joint_position()[static_cast<std::size_t>(j)];
    if (!q.allFinite()) return;
    model::forward_kinematics(model_, data_, q);

    CdrWriter tf;
    tf.u32(static_cast<std::uint32_t>(links_.size()));
    for (const int f : links_) {
      const auto& placement = data_.oMf[static_cast<std::size_t>(f)];
      tf.time(m.log_time);
      tf.string("world");
      tf.string(model_.frames()[static_cast<std::size_t>(f)].name);
      tf.vector3(placement.translation);
      tf.quaternion(Eigen::Quaterniond(placement.rotation));
    }
    writer.write_message(tf_channel_, tf_sequence_++, m.log_time, m.log_time, tf.bytes().data(), tf.bytes().size());

    // Contacts and measured forces (one arrow per end effector, 1 m per 1000 N).
    std::vector<Arrow> arrows;
    for (const auto& w : state.contact_wrenches()) {
      const std::string frame = w.frame().to_string();
      if (!w.in_contact() || !model_.has_frame(frame)) continue;
      const Eigen::Vector3d force(w.measured().force()[0], w.measured().force()[1], w.measured().force()[2]);
      if (!(force.norm() > 1.0) || !force.allFinite()) continue;
      const auto& at = data_.oMf[static_cast<std::size_t>(model_.frame_index(frame))];
      Arrow arrow;
      arrow.position = at.translation;
      arrow.orientation = Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d::UnitX(), force);
      arrow.length = force.norm() / 1000.0;
      arrows.push_back(arrow);
    }
    // The first update also holds the terrain and the links' shapes (they follow tf).
    CdrWriter update;
    update.u32(0);   // deletions
    update.u32(static_cast<std::uint32_t>(1 + (static_written_ ? 0 : 1 + link_visuals_.size())));
    if (!static_written_) write_static(update, m.log_time);
    entity(update, m.log_time, "world", "contacts", false, arrows, {}, contact_points_, {});
    writer.write_message(scene_channel_, scene_sequence_++, m.log_time, m.log_time, update.bytes().data(),
                         update.bytes().size());
  }

 private:
  static constexpr std::uint64_t kIntervalNs = 10'000'000;   // 100 Hz: what a viewer needs
  struct LinkVisuals {
    std::string link;
    std::vector<Cube> cubes;
    std::vector<Sphere> spheres;
    std::vector<Cylinder> cylinders;
  };

  // Terrain and the robot's link shapes, once: the links follow their frames (frame_locked).
  // Entities: 1 + link_visuals_.size().
  void write_static(CdrWriter& update, std::uint64_t time) {
    static_written_ = true;
    std::vector<Cube> terrain;
    if (scene_) {
      if (scene_->has_ground)
        terrain.push_back({Eigen::Vector3d(0, 0, scene_->ground_height - 0.005), Eigen::Vector3d(20, 20, 0.01),
                           Eigen::Quaterniond::Identity(), 0.75, 0.77, 0.8, 1.0});
      for (const auto& box : scene_->boxes)
        terrain.push_back({box.position, box.size, box.orientation, 0.45, 0.47, 0.5, 1.0});
    }
    entity(update, time, "world", "terrain", false, {}, terrain, {}, {});
    for (const auto& v : link_visuals_)
      entity(update, time, v.link, "robot/" + v.link, true, {}, v.cubes, v.spheres, v.cylinders);
  }

  model::RobotModel model_;
  model::RobotData data_;
  std::optional<sim::Scene> scene_;
  std::uint16_t robot_state_;
  int contacts_;
  std::uint16_t tf_channel_ = 0, scene_channel_ = 0;
  std::uint32_t tf_sequence_ = 0, scene_sequence_ = 0;
  std::vector<int> links_;
  std::vector<LinkVisuals> link_visuals_;
  std::vector<Sphere> contact_points_;
  std::uint64_t next_time_ = 0;
  bool static_written_ = false;
};

/// The file a parameter of this name names, resolved against the deployment's root.
std::string parameter_file(const runtime::Deployment& deployment, const std::set<std::string>& names) {
  for (const auto& p : deployment.processes)
    for (const auto& c : p.components)
      for (const auto& [name, value] : c.parameters)
        if (names.count(name) && !value.value.empty())
          return value.value[0] == '/' ? value.value : deployment.root_directory + "/" + value.value;
  return "";
}

}  // namespace

void add_foxglove_channels(runtime::Recorder& recorder, const runtime::Deployment& deployment) {
  mcap::Writer& writer = recorder.writer();
  int robot_state = -1, contacts = -1;
  for (const auto& channel : writer.channels()) {
    const std::string& type = writer.schemas().at(channel.schema_id - 1u).name;
    if (type == "foothold::msg::RobotState" && robot_state < 0) robot_state = channel.id;
    if (type == "foothold::msg::ContactSet" && (contacts < 0 || channel.topic == "detected_contacts"))
      contacts = channel.id;
  }
  const std::string robot = parameter_file(deployment, {"robot", "urdf"});
  if (robot_state < 0 || robot.empty()) return;   // nothing to draw: no derived channels
  const std::string urdf = model::read_robot_description(robot).urdf;   // a URDF or a description
  std::optional<sim::Scene> scene;
  const std::string scene_file = parameter_file(deployment, {"scene"});
  if (!scene_file.empty()) scene = sim::load_scene(scene_file);
  recorder.add_tap(std::make_unique<FoxgloveTap>(writer, read_text(urdf), urdf, std::move(scene),
                                                 static_cast<std::uint16_t>(robot_state), contacts));
}

}  // namespace foothold::tools
