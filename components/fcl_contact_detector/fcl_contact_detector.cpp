// fcl_contact_detector: the sole points of each foot that touch the terrain (section IV-D).
//
// Ports:   robot_state (in, RobotState)  ->  detected_contacts (out, ContactSet)
// The foot placements come from the robot model's forward kinematics of the measured state;
// the points from the sole (model::foot_sole: the first foot's URDF collision box or
// `sole_box`, mirrored in y for the second, as the plant reads it). Thresholds: see
// ContactDetector.
#include <algorithm>
#include <sstream>
#include <stdexcept>

#include "foothold/contacts/contact_detector.hpp"
#include "foothold/model/robot_description.hpp"
#include "foothold/model/robot_model.hpp"
#include "foothold/model/sole.hpp"
#include "foothold/plugin.hpp"
#include "foothold/saved_state_io.hpp"

namespace foothold::components {

class FclContactDetector final : public Component {
 public:
  void declare(Declarations& d) override {
    d.input(state_in_, "robot_state");
    d.output(contacts_out_, "detected_contacts");
    d.parameter("robot", robot_, "", "robot description (sim/robots/README.md) or URDF, relative: to the deployment root; required");
    d.parameter("scene", scene_, "sim/scenes/flat.xml", "terrain scene file");
    d.parameter("scene_seed", scene_seed_, -1,
                "seed of the scene's random obstacles (-1: the file's); give the plant and the "
                "detector the same", {-1, 1000000000000000});
    d.parameter("feet", feet_, "", "foot links (the second mirrors the first; empty: the robot description's)");
    d.parameter("sole_box", sole_box_, {}, "sole box of the first foot in its frame: centre x y z, size x y z, m (mirrored in y for "
                "the second; empty: the robot description's, else the foot's URDF collision box, as the plant reads it)",
                {-10.0, 10.0});
    d.parameter("sole_grid", grid_, {2, 2},
                "sole points: nx ny grid over the sole's bottom face, corners included (2 2: the corners)",
                {2.0, 5.0}, 2);
    d.parameter("touch_distance", settings_.touch_distance, 0.002, "a point touches at or below, m",
                {0.0, 0.1});
    d.parameter("edge_contacts", settings_.edge_contacts, true,
                "also report the edges of the obstacles' top faces under the soles (for a plant with edge_contacts)");
    d.parameter("release_distance", settings_.release_distance, 0.005,
                "a touching point is released above, m", {0.0, 0.1});
  }

  void configure(const ConfigureContext& context) override {
    const model::RobotDescription description = model::read_robot_parameter(robot_, context.resolve_path(robot_));
    model_ = std::make_unique<model::RobotModel>(model::RobotModel::from_urdf_file(description.urdf));
    data_ = model::make_data(*model_);
    const std::vector<std::string> names = model::described_feet(description, feet_);
    const model::SoleBox first = model::foot_sole(description.urdf, names, model::described_sole(description, sole_box_));
    if (!first.axis_aligned())
      throw std::invalid_argument("the sole box of '" + names[0] + "' is rotated in the foot frame; the detector "
                                  "samples an axis-aligned sole");
    std::vector<contacts::Foot> feet;
    frames_.clear();
    for (const std::string& name : names) {
      if (!model_->has_frame(name))
        throw std::invalid_argument("parameter 'feet': no link '" + name + "' in " + description.urdf);
      contacts::Foot foot{name, {}};
      // A grid over the sole's bottom face (2 x 2: its corners), x from the front, y from the
      // first foot's y_min side (mirrored on the second); the plant's `sole_grid` samples the
      // same sole, so both see the same points.
      const double x_max = first.centre.x() + 0.5 * first.size.x(), y_min = first.centre.y() - 0.5 * first.size.y();
      const double mirror = feet.empty() ? 1.0 : -1.0;
      const int nx = static_cast<int>(grid_[0]), ny = static_cast<int>(grid_[1]);
      for (int i = 0; i < nx; ++i)
        for (int j = 0; j < ny; ++j)
          foot.sole_points.emplace_back(x_max - first.size.x() * i / (nx - 1),
                                        mirror * (y_min + first.size.y() * j / (ny - 1)), first.height());
      feet.push_back(std::move(foot));
      frames_.push_back(model_->frame_index(name));
    }
    if (grid_[0] * grid_[1] * static_cast<double>(feet.size()) > 32)
      throw std::invalid_argument("parameter 'sole_grid': more than 32 sole points in all (the capacity of a ContactSet)");
    detector_ = std::make_unique<contacts::ContactDetector>(
        sim::load_scene(context.resolve_path(scene_), sim::SceneOverrides{scene_seed_}), std::move(feet), settings_);
    q_.setZero(model_->nq());
    poses_.assign(frames_.size(), Eigen::Isometry3d::Identity());
  }

  void activate() override {
    contacts_out_.preallocate([](msg::ContactSet& c) { c.points().reserve(msg::CONTACT_SET_CAPACITY); });
  }

  // The hysteresis of the touching set: a replacement (the same scene and soles) continues
  // exactly where this one was.
  bool save_state(SavedState& state) const override {
    StateWriter out(state, "fcl_contact_detector", 1);
    out.vector(detector_->touching_points());
    out.vector(detector_->touching_edge_ends());
    return true;
  }
  bool restore_state(const SavedState& state) override {
    StateReader in(state, "fcl_contact_detector", 1);
    if (!in.valid()) return false;
    std::vector<char> points = detector_->touching_points(), edges = detector_->touching_edge_ends();
    in.vector(points);
    in.vector(edges);
    detector_->set_touching(points, edges);
    return true;
  }

  UpdateStatus update(const Tick&) noexcept override {
    const msg::RobotState* state = state_in_.get();
    if (!state || !state_in_.fresh()) return UpdateStatus::ok;
    const auto nj = static_cast<std::size_t>(model_->nj());
    if (state->joint_position().size() != nj) {
      report("robot_state has %zu joints, the model %zu", state->joint_position().size(), nj);
      return UpdateStatus::error;
    }
    const auto& p = state->base_pose().position();
    const auto& o = state->base_pose().orientation();   // (w, x, y, z)
    q_ << p[0], p[1], p[2], o[1], o[2], o[3], o[0],
        Eigen::Map<const Eigen::VectorXd>(state->joint_position().data(), static_cast<Eigen::Index>(nj));
    model::forward_kinematics(*model_, data_, q_);
    for (std::size_t f = 0; f < frames_.size(); ++f) {
      const model::SE3& X = model::frame_placement(data_, frames_[f]);
      poses_[f].linear() = X.rotation;
      poses_[f].translation() = X.translation;
    }
    try {
      detector_->update(poses_);
    } catch (const std::exception& error) {
      report("contact query failed: %s", error.what());
      return UpdateStatus::error;
    }
    msg::ContactSet& out = contacts_out_.sample();
    out.points().clear();
    for (const auto& c : detector_->contacts()) {
      if (out.points().size() >= msg::CONTACT_SET_CAPACITY) break;
      out.points().emplace_back();
      msg::ContactPoint& point = out.points().back();
      point.body(detector_->feet()[static_cast<std::size_t>(c.foot)].body);
      for (int k = 0; k < 3; ++k) {
        point.position_local()[k] = c.position_local[k];
        point.position_world()[k] = c.position_world[k];
        point.normal_world()[k] = c.normal_world[k];
      }
      point.distance(c.distance);
    }
    contacts_out_.publish();
    return UpdateStatus::ok;
  }

 private:
  InputPort<msg::RobotState> state_in_;
  OutputPort<msg::ContactSet> contacts_out_;
  std::string robot_, scene_, feet_;
  std::int64_t scene_seed_ = -1;
  std::vector<double> sole_box_, grid_;
  contacts::DetectorSettings settings_;
  std::unique_ptr<model::RobotModel> model_;
  model::RobotData data_;
  std::vector<model::FrameIndex> frames_;
  std::unique_ptr<contacts::ContactDetector> detector_;
  Eigen::VectorXd q_;
  std::vector<Eigen::Isometry3d> poses_;
};

}  // namespace foothold::components

FOOTHOLD_PLUGIN(foothold::components::FclContactDetector, "fcl_contact_detector",
                "sole points touching the terrain (FCL): robot_state -> detected_contacts")
