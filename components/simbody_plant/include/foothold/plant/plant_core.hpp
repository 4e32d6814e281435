// The humanoid plant without the framework: a URDF robot built in Simbody (through
// foothold::model::SimbodyRobot, the same tree as the controller's model), standing on a
// terrain scene through penalty contact, torque controlled. No DDS; testable alone.
//
// Contact model. Contact points come from the URDF <collision> shapes: the bottom face of the
// box of each foot link gives sole points (4 corners + 2 mid-points of the long edges), the
// other shapes give fall-monitor points (a sphere: its centre with its radius; a box: its 8
// corners). Each point in the terrain gets
//   normal force      fn = max(0, k d - c vn)        (d: penetration depth, vn: normal speed)
//   tangential force  ft = -kt (p - a) - ct vt, saturated at mu fn
// where a is a per-point anchor on the terrain (stick: the anchor stays; slip: it is dragged so
// that the spring force is mu fn). The anchor makes static friction exact (no creep at rest),
// which a viscous regularisation only approximates.
// Integrator. A fixed-step semi-explicit (symplectic) Euler written on Simbody's realize():
// u += h udot(q, u); q += h N(q) u; base quaternion renormalised; one force evaluation per
// step, 0.5 ms by default, equal steps landing exactly on every tick. Its own code allocates
// nothing; Simbody's realize(Acceleration) allocates two small temporaries per step (its
// SemiExplicitEulerIntegrator allocated about 250 blocks per 1 ms tick). It takes the contact
// stiffness well at 0.5 ms. `Integrator::runge_kutta_merson` (Simbody's, error
// controlled) is there for accuracy tests (energy conservation); slower, allocates.
//
// Frames and units: world z up, SI. Joint order = foothold::model order (RobotModel::joints).
#pragma once

#include <Eigen/Core>
#include <map>
#include <memory>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "foothold/sim/scene.hpp"
#include "foothold/sim/terrain.hpp"

namespace SimTK {
class Integrator;
class State;
class MultibodySystem;
}  // namespace SimTK

namespace foothold::model {
class RobotModel;
class SimbodyRobot;
}  // namespace foothold::model

namespace foothold::plant {

/// A bad plant set-up (posture file, foot link, options); names file:line, link or joint.
class PlantError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

enum class Integrator { semi_explicit_euler, runge_kutta_merson };

struct PlantOptions {
  /// One or two links whose collision box is a sole (model::foot_sole: the second's box must
  /// mirror the first's); empty: no sole contacts.
  std::vector<std::string> feet;   ///< foot links (their soles carry the contact points)
  /// Contact points on the bottom face of each sole box: a grid of nx (along x) by ny points,
  /// corners included (3 x 2: the corners and the mid-points of the long edges). A denser grid
  /// lets obstacles smaller than the sole touch it somewhere other than its corners.
  int sole_grid_x = 3, sole_grid_y = 2;
  /// Sole box of the first foot in its frame (centre x y z, size x y z, m), mirrored in y for
  /// the second; empty: the feet's URDF <collision> boxes (robots with mesh feet need this).
  std::vector<double> sole_box;
  std::map<std::string, double> initial_joints;   ///< rad; joints not listed start at 0
  Eigen::Vector2d initial_base_xy = Eigen::Vector2d::Zero();   ///< m
  double initial_base_yaw = 0.0;                  ///< rad
  double drop_height = 0.0;          ///< lowest sole point above the terrain at t = 0, m
  /// Viscous joint damping, N m s/rad: one value for all joints or one per joint (model
  /// order). Evaluated at every integrator step, so it can be much stiffer than the
  /// derivative gain of a 1 kHz controller on light links.
  std::vector<double> joint_damping = {0.0};
  /// Reflected rotor inertia (armature) of each joint's actuator, kg m^2 (rotor inertia x
  /// gear ratio^2): one value or one per joint. Added to the child link as a flat disk about
  /// the joint axis (I along it, I/2 across) before Simbody sees the model; the URDF describes
  /// the links only. It is what makes a real geared joint hard to shake, and what lets a
  /// 1 kHz PD hold a light foot or wrist.
  std::vector<double> rotor_inertia = {0.0};
  double effort_limit_scale = 1.0;   ///< commands are clamped to scale * URDF effort limit
  double contact_stiffness = 1e5;    ///< per point, N/m
  double contact_damping = 250.0;    ///< per point, N s/m
  double tangential_stiffness = 5e4; ///< per point, N/m (stick spring)
  double tangential_damping = 150.0; ///< per point, N s/m
  double friction_scale = 1.0;       ///< multiplies the scene's Coulomb coefficients
  double fall_height = 0.4;          ///< base (root link) height below which the robot fell, m
  Integrator integrator = Integrator::semi_explicit_euler;
  double integrator_step = 5e-4;     ///< fixed step of semi_explicit_euler, s
  double accuracy = 1e-9;            ///< runge_kutta_merson relative accuracy
  bool gravity = true;
  bool contact = true;               ///< false: no terrain forces at all (free-floating tests)
  /// Also push on the soles with the edges of the boxes' top faces (EdgeContactSample): a sole
  /// tilted over an obstacle then rests on its edge. Off: sole points only, and an edge under a
  /// tilted sole cuts into it until a point enters the box (and is pushed out of its nearest
  /// face, often a side).
  bool edge_contacts = true;
};

/// One robot point that can touch the terrain.
struct ContactPoint {
  std::string link;                  ///< URDF link the shape belongs to
  int body = 0;                      ///< foothold::model body index
  Eigen::Vector3d local = Eigen::Vector3d::Zero();   ///< in the link's frame, m
  Eigen::Vector3d body_local = Eigen::Vector3d::Zero();   ///< in the body frame, m
  double radius = 0.0;               ///< sphere radius, m (0: a point)
  int foot = -1;                     ///< index in PlantOptions::feet, -1: not a sole point
};

/// What the last force evaluation found at one contact point.
struct ContactSample {
  Eigen::Vector3d position = Eigen::Vector3d::Zero();   ///< world, m (nearest point of a sphere)
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();    ///< terrain normal, world
  Eigen::Vector3d force = Eigen::Vector3d::Zero();      ///< on the robot, world, N
  double distance = 1e9;             ///< signed, m (< 0: penetration)
  bool sliding = false;
};

/// A terrain edge (sim::TerrainEdge) cutting into a sole's bottom face: one end of the part of
/// the edge that is in the sole, with the same penalty and stick-slip laws as a point, along
/// the sole's normal.
struct EdgeContactSample {
  bool active = false;
  int foot = -1;                     ///< index in PlantOptions::feet
  Eigen::Vector3d local = Eigen::Vector3d::Zero();      ///< on the sole face, foot link frame, m
  Eigen::Vector3d position = Eigen::Vector3d::Zero();   ///< on the sole face, world, m
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();    ///< the sole's normal (into the foot), world
  Eigen::Vector3d force = Eigen::Vector3d::Zero();      ///< on the robot, world, N
  double depth = 0.0;                ///< how far the edge is inside the sole, m
  bool sliding = false;
};

/// Contact wrench on one foot about its link frame origin, world axes.
struct FootWrench {
  Eigen::Vector3d force = Eigen::Vector3d::Zero();
  Eigen::Vector3d moment = Eigen::Vector3d::Zero();
  bool in_contact = false;
};


class PlantCore {
 public:
  /// `urdf_path`: the robot; its <collision> shapes are the contact geometry.
  PlantCore(const std::string& urdf_path, const sim::Scene& scene, const PlantOptions& options);
  ~PlantCore();
  PlantCore(const PlantCore&) = delete;
  PlantCore& operator=(const PlantCore&) = delete;

  /// The model simulated: the URDF's, plus the rotor inertias when PlantOptions sets them.
  const model::RobotModel& model() const { return *model_; }
  int joint_count() const { return static_cast<int>(torque_.size()); }

  /// Holds these joint torques (N m, model order, n = joint_count()) until the next call,
  /// clamped to the effort limits. The caller checks finiteness and size.
  void set_torques(const double* torque);
  const std::vector<double>& applied_torques() const { return torque_; }
  const std::vector<double>& effort_limits() const { return effort_limit_; }
  /// The inertia each joint's torque meets at the initial posture when every other coordinate
  /// (the floating base included) is free, 1 / (A^-1)_jj, rotor inertia included; kg m^2 or kg.
  const std::vector<double>& joint_inertias() const { return joint_inertia_; }

  /// Integrates to `time` (s, >= time()). Throws std::runtime_error when Simbody fails or the
  /// simulation diverged (the message says which knob to turn).
  void step_to(double time);
  double time() const;

  // ---- state at time() -------------------------------------------------------------------
  Eigen::Vector3d base_position() const;                 ///< world, m
  Eigen::Vector4d base_quaternion_wxyz() const;          ///< base -> world
  Eigen::Vector3d base_linear_velocity() const;          ///< of the base origin, world, m/s
  Eigen::Vector3d base_angular_velocity() const;         ///< world, rad/s
  double joint_position(int joint) const;
  double joint_velocity(int joint) const;
  /// Kinetic + gravitational potential energy, J (contact springs excluded).
  double mechanical_energy() const;
  Eigen::Vector3d center_of_mass() const;

  // ---- contact at time() (refreshed by step_to) ------------------------------------------
  const std::vector<ContactPoint>& contact_points() const { return points_; }
  const std::vector<ContactSample>& contact_samples() const { return samples_; }
  /// Edge contacts: foot f, terrain edge e, end k at [(f * edge count + e) * 2 + k].
  const std::vector<EdgeContactSample>& edge_contacts() const { return edge_samples_; }
  const std::vector<FootWrench>& foot_wrenches() const { return wrenches_; }
  const std::vector<std::string>& feet() const { return options_.feet; }
  /// World origin of foot link `foot` (the wrench reference point).
  Eigen::Vector3d foot_origin(int foot) const;

  /// Fall verdict at time(): empty while standing, else e.g.
  /// "fall: BODY at 0.31 m at t = 3.200 s" or "fall: RLEG_LINK3 touched the terrain at ...".
  const char* fall_verdict();

  /// Everything step_to() carries from one call to the next: the Simbody q and u, the time,
  /// the torques held, the stick anchors of the friction law and the contact samples, so
  /// that a plant of the same robot, scene and options continues exactly (a runtime swap).
  /// Exact with semi_explicit_euler; with runge_kutta_merson the integrator restarts from
  /// the state (its step-size history is not handed over). `Archive`: foothold::StateWriter
  /// / StateReader (saved_state_io.hpp) or anything with the same value/matrix/vector calls.
  template <class Archive>
  void save_state(Archive& a) const {
    std::vector<double> q, u;
    get_qu(q, u);
    a.value(static_cast<std::uint64_t>(q.size()));
    a.value(static_cast<std::uint64_t>(u.size()));
    a.vector(q);
    a.vector(u);
    const double t = time();
    a.value(t);
    state_fields(*this, a);
  }
  template <class Archive>
  void restore_state(Archive& a) {
    std::uint64_t nq = 0, nu = 0;
    a.value(nq);
    a.value(nu);
    std::vector<double> q(nq), u(nu);
    a.vector(q);
    a.vector(u);
    double t = 0;
    a.value(t);
    state_fields(*this, a);
    set_state(q, u, t);   // checks the sizes against this robot
  }

  /// The Simbody state at time() (for tests and benchmarks; read only).
  const SimTK::State& state() const;
  /// The Simbody system (e.g. for SimTK::Visualizer).
  const SimTK::MultibodySystem& system() const;

 private:
  class ContactForce;
  void build_contact_points(const std::string& urdf_path);
  void place_initially();
  void evaluate_contacts_for_output();
  void euler_step(double h);
  void get_qu(std::vector<double>& q, std::vector<double>& u) const;
  void set_state(const std::vector<double>& q, const std::vector<double>& u, double time);
  template <class Self, class Archive>
  static void state_fields(Self& p, Archive& a) {
    a.vector(p.torque_);
    a.vector(p.samples_);
    a.vector(p.anchors_);
    a.vector(p.anchor_primitive_);
    a.vector(p.edge_samples_);
    a.vector(p.edge_material_);
    a.vector(p.edge_anchors_);
    a.vector(p.wrenches_);
    a.value(p.verdict_);
  }

  PlantOptions options_;
  std::unique_ptr<model::RobotModel> model_;
  std::unique_ptr<model::SimbodyRobot> robot_;
  sim::Terrain terrain_;
  std::vector<double> torque_, effort_limit_, damping_, joint_inertia_;
  std::vector<ContactPoint> points_;
  std::vector<ContactSample> samples_;
  std::vector<Eigen::Vector3d> anchors_;      // per point, world
  std::vector<int> anchor_primitive_;         // terrain primitive of the anchor, -1: none
  // The bottom face of each sole box in its body's frame: x y in the face, z out of the
  // foot's sole into the foot; edges count as touching up to `thickness` into it.
  struct SoleFace {
    int body = 0;
    Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();   // face -> body
    Eigen::Vector3d centre = Eigen::Vector3d::Zero();         // in the body frame
    Eigen::Matrix3d rotation_in_link = Eigen::Matrix3d::Identity();   // face -> foot link
    Eigen::Vector3d centre_in_link = Eigen::Vector3d::Zero();
    double half_x = 0, half_y = 0, thickness = 0;
  };
  std::vector<SoleFace> soles_;               // per foot
  std::vector<EdgeContactSample> edge_samples_;
  std::vector<Eigen::Vector3d> edge_material_;   // per edge end: where on the face (face frame) its anchor holds
  std::vector<Eigen::Vector3d> edge_anchors_;    // per edge end, world
  std::vector<FootWrench> wrenches_;
  std::vector<std::pair<int, Eigen::Vector3d>> foot_frames_;   // body, link origin in the body
  std::vector<int> joint_u_, joint_q_;        // Simbody indices of the joints
  std::unique_ptr<SimTK::Integrator> integrator_;   // runge_kutta_merson only
  struct Stepper;                                  // semi_explicit_euler work space
  std::unique_ptr<Stepper> stepper_;
  double time_ = 0.0;                              // s, semi_explicit_euler
  char verdict_[160] = {};
};

}  // namespace foothold::plant
