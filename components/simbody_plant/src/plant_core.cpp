#include "foothold/plant/plant_core.hpp"

#include "foothold/model/sole.hpp"

#include <Simbody.h>
#include <tinyxml2.h>
#include <urdf_parser/urdf_parser.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <sstream>

#include "foothold/model/robot_model.hpp"
#include "foothold/model/simbody_model.hpp"

namespace foothold::plant {

struct PlantCore::Stepper {
  SimTK::Vector u, q, qdot;                     // next u and q, N(q) u
  std::vector<std::pair<int, int>> u_owner;     // Simbody u index -> (body, which)
  std::vector<std::pair<int, int>> q_owner;     // Simbody q index -> (body, which)
  int base_quaternion = 0;
};

namespace {

SimTK::Vec3 to_simbody(const Eigen::Vector3d& v) { return {v.x(), v.y(), v.z()}; }
Eigen::Vector3d to_eigen(const SimTK::Vec3& v) { return {v[0], v[1], v[2]}; }
Eigen::Matrix3d to_eigen(const SimTK::Rotation& R) {
  Eigen::Matrix3d out;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) out(r, c) = R[r][c];
  return out;
}

Eigen::Vector3d to_eigen(const urdf::Vector3& v) { return {v.x, v.y, v.z}; }
Eigen::Matrix3d to_eigen(const urdf::Rotation& r) {
  return Eigen::Quaterniond(r.w, r.x, r.y, r.z).normalized().toRotationMatrix();
}

}  // namespace

// Joint torques + damping + penalty contact, evaluated at every realize(Dynamics). Writes the
// per-point results into the plant's preallocated buffers (the Custom force API is const;
// the plant owns the buffers and reads them only between evaluations).
class PlantCore::ContactForce final : public SimTK::Force::Custom::Implementation {
 public:
  explicit ContactForce(PlantCore& plant) : plant_(plant) {}

  void calcForce(const SimTK::State& state, SimTK::Vector_<SimTK::SpatialVec>& body_forces,
                 SimTK::Vector_<SimTK::Vec3>&, SimTK::Vector& mobility_forces) const override {
    PlantCore& p = plant_;
    const SimTK::Vector& u = state.getU();
    for (std::size_t j = 0; j < p.torque_.size(); ++j) {
      const int index = p.joint_u_[j];
      mobility_forces[index] += p.torque_[j] - p.damping_[j] * u[index];
    }
    const auto& bodies = p.robot_->mobilized_bodies();
    const PlantOptions& o = p.options_;
    for (std::size_t i = 0; i < p.points_.size(); ++i) {
      const ContactPoint& point = p.points_[i];
      ContactSample& sample = p.samples_[i];
      const SimTK::MobilizedBody& body = bodies[static_cast<std::size_t>(point.body)];
      const SimTK::Vec3 station = to_simbody(point.body_local);
      const Eigen::Vector3d centre = to_eigen(body.findStationLocationInGround(state, station));
      const sim::TerrainQuery terrain = p.terrain_.query(centre);
      sample.distance = terrain.distance - point.radius;
      sample.normal = terrain.normal;
      sample.position = centre - point.radius * terrain.normal;
      sample.force.setZero();
      sample.sliding = false;
      if (!o.contact || sample.distance >= 0.0) {
        p.anchor_primitive_[i] = -1;   // released: the next touch anchors afresh
        continue;
      }

      // A new contact (or one that moved to another primitive) anchors where it touches.
      if (p.anchor_primitive_[i] != terrain.primitive) p.anchors_[i] = sample.position;
      p.anchor_primitive_[i] = terrain.primitive;
      const Eigen::Vector3d velocity = to_eigen(body.findStationVelocityInGround(state, station));
      sample.force = penalty_force(-sample.distance, terrain.normal, sample.position, velocity,
                                   terrain.friction, &p.anchors_[i], &sample.sliding);
      body.applyForceToBodyPoint(state, station, to_simbody(sample.force), body_forces);
    }
    if (o.edge_contacts)
      for (std::size_t f = 0; f < p.soles_.size(); ++f) add_edge_contacts(state, f, body_forces);
  }

  SimTK::Real calcPotentialEnergy(const SimTK::State&) const override { return 0; }

 private:
  // The contact law at one touching point: `depth` > 0 into the terrain along the unit normal
  // `n` (out of the terrain), at `position` moving at `velocity` (world). Normal: spring-damper,
  // never pulling. Tangential: a stick spring to `*anchor`, saturated at mu fn; on slip the
  // anchor is dragged so that the spring alone would give the Coulomb force (the next stick
  // starts from there, without a jump). The anchor advances with the force evaluations:
  // semi-explicit Euler evaluates once per step, at the state it steps from, so this is the
  // stick-slip state update; a repeated evaluation at the same state is harmless (an anchor
  // that slipped is left at the Coulomb limit, and stays there).
  Eigen::Vector3d penalty_force(double depth, const Eigen::Vector3d& n, const Eigen::Vector3d& position,
                                const Eigen::Vector3d& velocity, double friction, Eigen::Vector3d* anchor,
                                bool* sliding) const {
    const PlantOptions& o = plant_.options_;
    const double normal_speed = velocity.dot(n);
    const double fn = std::max(0.0, o.contact_stiffness * depth - o.contact_damping * normal_speed);
    Eigen::Vector3d stretch = position - *anchor;
    stretch -= n * stretch.dot(n);
    const Eigen::Vector3d tangential_velocity = velocity - n * normal_speed;
    Eigen::Vector3d ft = -o.tangential_stiffness * stretch - o.tangential_damping * tangential_velocity;
    const double limit = o.friction_scale * friction * fn;
    const double magnitude = ft.norm();
    *sliding = magnitude > limit;
    if (*sliding) {
      ft *= magnitude > 0 ? limit / magnitude : 0.0;
      *anchor = position + ft / o.tangential_stiffness;
    }
    return fn * n + ft;
  }

  // Terrain edges against the bottom face of sole `f`. Points on the sole see an obstacle only
  // where they are: a sole tilted over an obstacle's edge rests on that edge between its
  // points, and with points alone the edge would cut into the sole until a point came in
  // through the box's side and was pushed out sideways (the foot slides off). Each edge is
  // clipped to the face's rectangle and to the depths (0, thickness] into the foot; the two
  // ends of what remains push along the face's normal with the point law, each with its own
  // depth (a coarse stand-in for the load spread along the line: its resultant sits nearer
  // the deeper end than a uniform line spring's would, and does not grow with the length,
  // as the sole points' do not grow with the area they stand for). The friction
  // anchor of an end is tied to the face point it was made at; when the end moves along the
  // face (the foot rolls over the edge), it moves with it and keeps its stretch.
  void add_edge_contacts(const SimTK::State& state, std::size_t f,
                         SimTK::Vector_<SimTK::SpatialVec>& body_forces) const {
    PlantCore& p = plant_;
    const SoleFace& sole = p.soles_[f];
    const auto& edges = p.terrain_.top_edges();
    const SimTK::MobilizedBody& body = p.robot_->mobilized_bodies()[static_cast<std::size_t>(sole.body)];
    const SimTK::Transform& X_GB = body.getBodyTransform(state);
    const Eigen::Matrix3d R_GB = to_eigen(X_GB.R());
    sim::Face face;
    face.rotation = R_GB * sole.rotation;
    face.centre = to_eigen(X_GB.p()) + R_GB * sole.centre;
    face.half_x = sole.half_x;
    face.half_y = sole.half_y;
    const Eigen::Vector3d n = face.rotation.col(2);
    for (std::size_t e = 0; e < edges.size(); ++e) {
      const std::size_t slot = (f * edges.size() + e) * 2;
      const sim::TerrainEdge& edge = edges[e];
      const sim::EdgeOverFace over =
          p.options_.contact ? sim::edge_over_face(edge, face, 0.0, sole.thickness) : sim::EdgeOverFace{};
      for (std::size_t k = 0; k < 2; ++k) {
        EdgeContactSample& sample = p.edge_samples_[slot + k];
        const Eigen::Vector3d& q = over.ends[k];
        // An end starts only where the edge comes in through the face (shallow).
        if (!over.found || !over.counted[k] || q.z() <= 0.0 || (!sample.active && q.z() > sim::kEdgeEntryDepth)) {
          sample = EdgeContactSample{};
          continue;
        }
        const Eigen::Vector3d on_face(q.x(), q.y(), 0.0);
        const Eigen::Vector3d position = face.centre + face.rotation * on_face;
        Eigen::Vector3d& anchor = p.edge_anchors_[slot + k];
        Eigen::Vector3d& material = p.edge_material_[slot + k];
        if (!sample.active) anchor = position;
        else anchor = position - (face.centre + face.rotation * material - anchor);   // keep the stretch
        material = on_face;
        const SimTK::Vec3 station = to_simbody(sole.centre + sole.rotation * on_face);
        const Eigen::Vector3d velocity = to_eigen(body.findStationVelocityInGround(state, station));
        sample.active = true;
        sample.foot = static_cast<int>(f);
        sample.local = sole.centre_in_link + sole.rotation_in_link * on_face;
        sample.normal = n;
        sample.position = position;
        sample.depth = q.z();
        sample.force = penalty_force(q.z(), n, position, velocity, edge.friction, &anchor, &sample.sliding);
        body.applyForceToBodyPoint(state, station, to_simbody(sample.force), body_forces);
      }
    }
  }

  PlantCore& plant_;
};

PlantCore::PlantCore(const std::string& urdf_path, const sim::Scene& scene,
                     const PlantOptions& options)
    : options_(options),
      model_(std::make_unique<model::RobotModel>(model::RobotModel::from_urdf_file(urdf_path))),
      terrain_(scene) {
  try {
    model_ = std::make_unique<model::RobotModel>(model::load_with_rotor_inertia(urdf_path, options_.rotor_inertia));
  } catch (const std::invalid_argument& error) {
    throw PlantError(error.what());
  }
  robot_ = model::make_simbody_robot(*model_);
  if (!(options_.integrator_step > 0.0 && options_.integrator_step <= 0.01))
    throw PlantError("integrator_step " + std::to_string(options_.integrator_step) +
                     " s out of range; expected (0, 0.01]");
  const auto& joints = model_->joints();
  torque_.assign(joints.size(), 0.0);
  for (const auto& joint : joints)
    effort_limit_.push_back(joint.effort_limit * options_.effort_limit_scale);
  damping_ = model::per_joint_values(options_.joint_damping, joints.size(), "joint_damping");
  build_contact_points(urdf_path);

  SimTK::Force::Custom(robot_->forces(), new ContactForce(*this));
  SimTK::MultibodySystem& system = robot_->system();
  system.realizeTopology();
  SimTK::State& state = robot_->state();
  state = system.getDefaultState();
  if (!options_.gravity) robot_->forces().setForceIsDisabled(state, SimTK::ForceIndex(0), true);
  system.realizeModel(state);
  const auto& bodies = robot_->mobilized_bodies();
  for (const auto& joint : joints) {
    joint_u_.push_back(bodies[static_cast<std::size_t>(joint.body)].getFirstUIndex(state));
    joint_q_.push_back(bodies[static_cast<std::size_t>(joint.body)].getFirstQIndex(state));
  }
  place_initially();
  {
    // Sizes the safe command's gains (command_loss.hpp): the inertia a joint's torque meets
    // when every other coordinate, the floating base included, is free, 1 / (A^-1)_jj. The
    // diagonal A_jj (every other coordinate locked) overstates it tenfold for the chest yaw
    // (the upper body against the light waist), and a PD sized on it chatters at 1 kHz.
    const Eigen::MatrixXd inverse = robot_->mass_matrix().inverse();
    joint_inertia_.resize(torque_.size());
    for (std::size_t j = 0; j < torque_.size(); ++j)
      joint_inertia_[j] = 1.0 / inverse(6 + static_cast<Eigen::Index>(j), 6 + static_cast<Eigen::Index>(j));
  }

  if (options_.integrator == Integrator::runge_kutta_merson) {
    integrator_ = std::make_unique<SimTK::RungeKuttaMersonIntegrator>(system);
    integrator_->setAccuracy(options_.accuracy);
    integrator_->setAllowInterpolation(false);   // land exactly on every tick
    integrator_->setProjectEveryStep(false);
    integrator_->initialize(state);
  } else {
    stepper_ = std::make_unique<Stepper>();
    stepper_->u.resize(state.getNU());
    stepper_->q.resize(state.getNQ());
    stepper_->qdot.resize(state.getNQ());
    stepper_->u_owner.resize(static_cast<std::size_t>(state.getNU()));
    stepper_->q_owner.resize(static_cast<std::size_t>(state.getNQ()));
    for (std::size_t b = 0; b < bodies.size(); ++b) {
      for (int k = 0; k < bodies[b].getNumU(state); ++k)
        stepper_->u_owner[static_cast<std::size_t>(bodies[b].getFirstUIndex(state) + k)] = {static_cast<int>(b), k};
      for (int k = 0; k < bodies[b].getNumQ(state); ++k)
        stepper_->q_owner[static_cast<std::size_t>(bodies[b].getFirstQIndex(state) + k)] = {static_cast<int>(b), k};
    }
    stepper_->base_quaternion = bodies[0].getFirstQIndex(state);   // Free: q = (w x y z, p)
  }
  evaluate_contacts_for_output();
}

PlantCore::~PlantCore() = default;

void PlantCore::build_contact_points(const std::string& urdf_path) {
  if (options_.sole_grid_x < 2 || options_.sole_grid_y < 2 || options_.sole_grid_x > 20 || options_.sole_grid_y > 20)
    throw PlantError("sole_grid " + std::to_string(options_.sole_grid_x) + " x " +
                     std::to_string(options_.sole_grid_y) + " out of range; expected 2..20 points per side");
  const urdf::ModelInterfaceSharedPtr urdf = urdf::parseURDFFile(urdf_path);
  if (!urdf) throw PlantError(urdf_path + ": urdfdom cannot read the collision shapes");
  auto add = [this](const std::string& link, const Eigen::Vector3d& local, double radius, int foot) {
    const model::Frame& frame = model_->frames()[static_cast<std::size_t>(model_->frame_index(link))];
    ContactPoint point;
    point.link = link;
    point.body = frame.body;
    point.local = local;
    point.body_local = frame.placement.act(local);
    point.radius = radius;
    point.foot = foot;
    points_.push_back(point);
  };
  // One sole for every component (model::foot_sole): the first foot's, mirrored for the second.
  model::SoleBox first;
  try {   // also refuses more than two feet
    if (!options_.feet.empty()) first = model::foot_sole(urdf_path, options_.feet, options_.sole_box);
  } catch (const std::invalid_argument& error) {
    throw PlantError(error.what());
  }
  for (std::size_t foot = 0; foot < options_.feet.size(); ++foot) {
    const std::string& name = options_.feet[foot];
    const model::SoleBox sole = foot == 0 ? first : first.mirrored();
    const Eigen::Matrix3d R = sole.rotation;
    const Eigen::Vector3d c = sole.centre, size = sole.size;
    const model::Frame& frame = model_->frames()[static_cast<std::size_t>(model_->frame_index(name))];
    foot_frames_.emplace_back(frame.body, frame.placement.translation);
    const double hx = size.x() / 2, hy = size.y() / 2, hz = size.z() / 2;
    if (options_.edge_contacts && 2 * hz <= sim::kEdgeEntryDepth)
      throw PlantError("foot '" + name + "': a sole box " + std::to_string(2 * hz) +
                       " m thick is too thin for edge_contacts; expected more than " +
                       std::to_string(sim::kEdgeEntryDepth) + " m");
    const Eigen::Vector3d face_centre = c + R * Eigen::Vector3d(0, 0, -hz);
    soles_.push_back({frame.body, frame.placement.rotation * R, frame.placement.act(face_centre), R, face_centre,
                      hx, hy, 2 * hz});
    // Bottom face: a grid of sole_grid_x by sole_grid_y points, corners included.
    for (int i = 0; i < options_.sole_grid_x; ++i) {
      const double x = hx - 2 * hx * i / (options_.sole_grid_x - 1);
      for (int j = 0; j < options_.sole_grid_y; ++j) {
        const double y = -hy + 2 * hy * j / (options_.sole_grid_y - 1);
        add(name, c + R * Eigen::Vector3d(x, y, -hz), 0.0, static_cast<int>(foot));
      }
    }
  }
  std::vector<urdf::LinkSharedPtr> links;
  urdf->getLinks(links);
  std::sort(links.begin(), links.end(), [](const auto& a, const auto& b) { return a->name < b->name; });
  for (const auto& link : links) {
    if (std::find(options_.feet.begin(), options_.feet.end(), link->name) != options_.feet.end()) continue;
    for (const auto& collision : link->collision_array) {
      if (!collision || !collision->geometry) continue;
      const Eigen::Matrix3d R = to_eigen(collision->origin.rotation);
      const Eigen::Vector3d c = to_eigen(collision->origin.position);
      const urdf::Geometry& g = *collision->geometry;
      if (g.type == urdf::Geometry::SPHERE) {
        add(link->name, c, static_cast<const urdf::Sphere&>(g).radius, -1);
      } else if (g.type == urdf::Geometry::BOX) {
        const auto& d = static_cast<const urdf::Box&>(g).dim;
        for (double x : {-d.x / 2, d.x / 2})
          for (double y : {-d.y / 2, d.y / 2})
            for (double z : {-d.z / 2, d.z / 2}) add(link->name, c + R * Eigen::Vector3d(x, y, z), 0.0, -1);
      } else if (g.type == urdf::Geometry::CYLINDER) {
        const auto& cyl = static_cast<const urdf::Cylinder&>(g);   // end-cap centres, as spheres
        for (double z : {-cyl.length / 2, cyl.length / 2})
          add(link->name, c + R * Eigen::Vector3d(0, 0, z), cyl.radius, -1);
      }
      // Meshes are not contact geometry here.
    }
  }
  samples_.assign(points_.size(), ContactSample{});
  anchors_.assign(points_.size(), Eigen::Vector3d::Zero());
  anchor_primitive_.assign(points_.size(), -1);
  const std::size_t edge_ends = options_.edge_contacts ? soles_.size() * terrain_.top_edges().size() * 2 : 0;
  edge_samples_.assign(edge_ends, EdgeContactSample{});
  edge_material_.assign(edge_ends, Eigen::Vector3d::Zero());
  edge_anchors_.assign(edge_ends, Eigen::Vector3d::Zero());
  wrenches_.assign(options_.feet.size(), FootWrench{});
}

void PlantCore::place_initially() {
  const auto& joints = model_->joints();
  Eigen::VectorXd q = Eigen::VectorXd::Zero(model_->nq());
  const Eigen::Quaterniond yaw(Eigen::AngleAxisd(options_.initial_base_yaw, Eigen::Vector3d::UnitZ()));
  q.segment<4>(3) = yaw.coeffs();   // (x, y, z, w)
  q.head<2>() = options_.initial_base_xy;
  q[2] = 10.0;   // measure from above the terrain, so that boxes are seen from their top
  for (const auto& [name, angle] : options_.initial_joints) {
    const auto it = std::find_if(joints.begin(), joints.end(), [&](const auto& j) { return j.name == name; });
    if (it == joints.end()) throw PlantError("initial posture: '" + name + "' is not a joint of the robot");
    if (angle < it->lower_position - 1e-9 || angle > it->upper_position + 1e-9)
      throw PlantError("initial posture: joint '" + name + "' at " + std::to_string(angle) +
                       " rad is outside its limits [" + std::to_string(it->lower_position) + ", " +
                       std::to_string(it->upper_position) + "]");
    q[7 + (it - joints.begin())] = angle;
  }
  const Eigen::VectorXd v = Eigen::VectorXd::Zero(model_->nv());
  robot_->set_state(q, v);
  // Lift (or lower) the robot so that its lowest sole point is drop_height above the terrain.
  double lowest = std::numeric_limits<double>::infinity();
  const auto& bodies = robot_->mobilized_bodies();
  for (const auto& point : points_) {
    if (point.foot < 0) continue;
    const Eigen::Vector3d p = to_eigen(bodies[static_cast<std::size_t>(point.body)].findStationLocationInGround(
        robot_->state(), to_simbody(point.body_local)));
    // Height above the terrain right below the point (a Euclidean distance from high above
    // would pick a raised box next to the feet instead of the ground under them).
    const double below = terrain_.height_below(p.x(), p.y(), p.z());
    if (std::isfinite(below)) lowest = std::min(lowest, p.z() - below);
  }
  if (std::isfinite(lowest) && lowest < 1e8) {
    q[2] += options_.drop_height - lowest;
  } else {
    q[2] += 1.0 + options_.drop_height;   // no terrain under the feet: start 1 m up
  }
  robot_->set_state(q, v);
}

void PlantCore::set_torques(const double* torque) {
  for (std::size_t j = 0; j < torque_.size(); ++j)
    torque_[j] = std::clamp(torque[j], -effort_limit_[j], effort_limit_[j]);
  // The forces changed without the state changing: Simbody must not reuse them.
  if (integrator_) {
    integrator_->reinitialize(SimTK::Stage::Dynamics, false);
  } else {
    // Rewriting one u (with its own value) through Simbody's compiled setter invalidates the
    // Velocity stage and everything above it, forces included (see euler_step on why not
    // State's inline invalidation).
    const SimTK::MobilizedBody& body = robot_->mobilized_bodies()[1];
    body.setOneU(robot_->state(), 0, body.getOneU(robot_->state(), 0));
  }
}

const SimTK::State& PlantCore::state() const {
  return integrator_ ? integrator_->getState() : robot_->state();
}

double PlantCore::time() const { return integrator_ ? integrator_->getTime() : time_; }

void PlantCore::euler_step(double h) {
  // Semi-explicit (symplectic) Euler: u1 = u0 + h udot(q0, u0), q1 = q0 + h N(q0) u1.
  // The new values go into the state through MobilizedBody::setOneU/setOneQ, compiled inside
  // Simbody: Debian's Simbody 3.7 header-inline State mutators (updU/updQ/setTime) crash
  // against the shipped library when the caller is compiled with NDEBUG (foothold::simbody
  // now undefines it; the compiled setters are safe either way). The Simbody state's own time
  // stays 0 (nothing here depends on time); the plant keeps the time.
  const SimTK::MultibodySystem& system = robot_->system();
  const SimTK::State& s = robot_->state();
  Stepper& k = *stepper_;
  system.realize(s, SimTK::Stage::Acceleration);
  const SimTK::Vector& u0 = s.getU();
  const SimTK::Vector& udot = s.getUDot();
  for (int i = 0; i < k.u.size(); ++i) k.u[i] = u0[i] + h * udot[i];
  robot_->matter().multiplyByN(s, false, k.u, k.qdot);   // Position stage still valid
  const SimTK::Vector& q0 = s.getQ();
  for (int i = 0; i < k.q.size(); ++i) k.q[i] = q0[i] + h * k.qdot[i];
  double norm = 0;
  for (int i = 0; i < 4; ++i) norm += k.q[k.base_quaternion + i] * k.q[k.base_quaternion + i];
  norm = std::sqrt(norm);
  for (int i = 0; i < 4; ++i) k.q[k.base_quaternion + i] /= norm;
  SimTK::State& out = robot_->state();
  const auto& bodies = robot_->mobilized_bodies();
  for (int i = 0; i < k.u.size(); ++i) {
    const auto& [body, which] = k.u_owner[static_cast<std::size_t>(i)];
    bodies[static_cast<std::size_t>(body)].setOneU(out, which, k.u[i]);
  }
  for (int i = 0; i < k.q.size(); ++i) {
    const auto& [body, which] = k.q_owner[static_cast<std::size_t>(i)];
    bodies[static_cast<std::size_t>(body)].setOneQ(out, which, k.q[i]);
  }
}

void PlantCore::get_qu(std::vector<double>& q, std::vector<double>& u) const {
  const SimTK::State& s = state();
  q.resize(static_cast<std::size_t>(s.getNQ()));
  u.resize(static_cast<std::size_t>(s.getNU()));
  for (int i = 0; i < s.getNQ(); ++i) q[static_cast<std::size_t>(i)] = s.getQ()[i];
  for (int i = 0; i < s.getNU(); ++i) u[static_cast<std::size_t>(i)] = s.getU()[i];
}

void PlantCore::set_state(const std::vector<double>& q, const std::vector<double>& u,
                          double time) {
  const SimTK::State& now = state();
  if (static_cast<int>(q.size()) != now.getNQ() || static_cast<int>(u.size()) != now.getNU())
    throw PlantError("saved plant state of " + std::to_string(q.size()) + " q and " +
                     std::to_string(u.size()) + " u, this robot has " +
                     std::to_string(now.getNQ()) + " and " + std::to_string(now.getNU()));
  if (!std::isfinite(time)) throw PlantError("saved plant state: non-finite time");
  // The compiled setters, as in euler_step (Debian's inline State mutators are unsafe).
  const auto write = [&](SimTK::State& into) {
    for (const auto& body : robot_->mobilized_bodies()) {
      for (int i = 0; i < body.getNumQ(into); ++i)
        body.setOneQ(into, i, q[static_cast<std::size_t>(body.getFirstQIndex(into) + i)]);
      for (int i = 0; i < body.getNumU(into); ++i)
        body.setOneU(into, i, u[static_cast<std::size_t>(body.getFirstUIndex(into) + i)]);
    }
  };
  write(robot_->state());
  if (integrator_) {   // a fresh start of the integrator from that state
    SimTK::State restarted = integrator_->getState();
    write(restarted);
    restarted.setTime(time);
    integrator_->initialize(restarted);
  } else {
    time_ = time;
  }
}

void PlantCore::step_to(double t) {
  const double start = time();
  if (t <= start) return;
  if (integrator_) {
    // stepTo returns at every noteworthy point (start, reinitialisation): go on until t is
    // reached exactly (interpolation is off, so the last step lands on t).
    for (int calls = 0; integrator_->getTime() < t && calls < 100000; ++calls) integrator_->stepTo(t);
  } else {
    // Equal steps no longer than integrator_step that land exactly on t.
    const int steps = std::max(1, static_cast<int>(std::ceil((t - start) / options_.integrator_step - 1e-9)));
    const double h = (t - start) / steps;
    for (int k = 0; k < steps; ++k) euler_step(h);
    time_ = t;
  }
  evaluate_contacts_for_output();
  // An explicit step that is too long for the stiffest mode (a light link with strong
  // damping, stiff contact) blows up within a few ticks: say so instead of publishing it.
  const Eigen::Vector3d p = base_position();
  if (!p.allFinite() || p.norm() > 1e4)
    throw std::runtime_error("the simulation diverged (base at " + std::to_string(p.z()) +
                             " m): integrator_step too long for the stiffness or damping; "
                             "lower it, or raise rotor_inertia on light joints");
}

void PlantCore::evaluate_contacts_for_output() {
  // Contact forces at the state reached (what a sensor would read now).
  robot_->system().realize(state(), SimTK::Stage::Dynamics);
  for (std::size_t f = 0; f < wrenches_.size(); ++f) {
    wrenches_[f] = FootWrench{};
    const Eigen::Vector3d origin = foot_origin(static_cast<int>(f));
    for (std::size_t i = 0; i < points_.size(); ++i) {
      if (points_[i].foot != static_cast<int>(f)) continue;
      const ContactSample& s = samples_[i];
      wrenches_[f].force += s.force;
      wrenches_[f].moment += (s.position - origin).cross(s.force);
      wrenches_[f].in_contact = wrenches_[f].in_contact || s.distance < 0.0;
    }
    for (const EdgeContactSample& s : edge_samples_) {
      if (!s.active || s.foot != static_cast<int>(f)) continue;
      wrenches_[f].force += s.force;
      wrenches_[f].moment += (s.position - origin).cross(s.force);
      wrenches_[f].in_contact = true;
    }
  }
}

Eigen::Vector3d PlantCore::foot_origin(int foot) const {
  const auto& [body, origin] = foot_frames_[static_cast<std::size_t>(foot)];
  return to_eigen(robot_->mobilized_bodies()[static_cast<std::size_t>(body)].findStationLocationInGround(
      state(), to_simbody(origin)));
}

Eigen::Vector3d PlantCore::base_position() const {
  return to_eigen(robot_->mobilized_bodies()[0].getBodyTransform(state()).p());
}

Eigen::Vector4d PlantCore::base_quaternion_wxyz() const {
  const SimTK::Quaternion quat =
      robot_->mobilized_bodies()[0].getBodyTransform(state()).R().convertRotationToQuaternion();
  return {quat[0], quat[1], quat[2], quat[3]};
}

Eigen::Vector3d PlantCore::base_linear_velocity() const {
  return to_eigen(robot_->mobilized_bodies()[0].getBodyVelocity(state())[1]);
}

Eigen::Vector3d PlantCore::base_angular_velocity() const {
  return to_eigen(robot_->mobilized_bodies()[0].getBodyVelocity(state())[0]);
}

double PlantCore::joint_position(int joint) const { return state().getQ()[joint_q_[static_cast<std::size_t>(joint)]]; }
double PlantCore::joint_velocity(int joint) const { return state().getU()[joint_u_[static_cast<std::size_t>(joint)]]; }

double PlantCore::mechanical_energy() const {
  robot_->system().realize(state(), SimTK::Stage::Dynamics);
  return robot_->system().calcEnergy(state());
}

Eigen::Vector3d PlantCore::center_of_mass() const {
  return to_eigen(robot_->matter().calcSystemMassCenterLocationInGround(state()));
}

const char* PlantCore::fall_verdict() {
  verdict_[0] = '\0';
  const double height = base_position().z();
  if (height < options_.fall_height) {
    std::snprintf(verdict_, sizeof verdict_, "fall: %s at %.2f m at t = %.3f s (fall_height %.2f m)",
                  model_->bodies()[0].name.c_str(), height, time(), options_.fall_height);
    return verdict_;
  }
  for (std::size_t i = 0; i < points_.size(); ++i) {
    if (points_[i].foot >= 0 || samples_[i].distance >= 0.0) continue;
    std::snprintf(verdict_, sizeof verdict_,
                  "fall: %s touched the terrain at t = %.3f s (%s at %.2f m)",
                  points_[i].link.c_str(), time(), model_->bodies()[0].name.c_str(), height);
    return verdict_;
  }
  return verdict_;
}

const SimTK::MultibodySystem& PlantCore::system() const { return robot_->system(); }

}  // namespace foothold::plant
