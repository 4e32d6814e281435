// foothold robot model: URDF -> free-flyer rigid-body tree, Pinocchio-style Model/Data split.
//
// ---------------------------------------------------------------------------------------------
// CONVENTIONS
//  Configuration q (size nq = 7 + nj):
//    q[0:3]  base origin position, world frame
//    q[3:7]  base orientation, unit quaternion stored (x, y, z, w)  (Eigen coeffs() order,
//            same as Pinocchio); it maps base-frame vectors to world-frame vectors.
//    q[7:]   joint positions (rad or m) in actuated-joint order (see below). Continuous joints
//            are a plain angle (1 coordinate, unlike Pinocchio's cos/sin pair).
//    The quaternion is normalized whenever it is read, so a slightly non-unit q is tolerated.
//  Velocity v (size nv = 6 + nj):
//    v[0:3]  base linear velocity of the base origin, expressed in the BASE (local) frame
//    v[3:6]  base angular velocity, expressed in the BASE (local) frame
//    v[6:]   joint velocities.
//    (Pinocchio's free-flyer convention.) Accelerations vdot are the time derivatives of these
//    components; generalized forces conjugate to v[0:6] are the base wrench [force; moment] in
//    the base frame, about the base origin.
//  Dynamics:   A(q) vdot + b(q, v) = tau_generalized   (tau_generalized = S^T tau + J^T f),
//    gravity is (0, 0, -9.81) m/s^2 in world.
//  Actuated joint order: depth-first pre-order of the URDF tree starting at the root link;
//    siblings are visited in urdfdom's child order (which is the joint-name order).
//    Joint k has q index 7 + k and v index 6 + k.  Body k+1 is moved by joint k; body 0 is the
//    free-flyer base (the URDF root link, with all links attached to it by fixed joints).
//  Fixed joints are merged: their child link's inertia is added to the parent body, and the link
//    (and the fixed joint) stay available as named frames.
//  Massless links: a link without <inertial> is massless (urdfdom semantics). This is accepted as
//    long as the joint-space inertia matrix stays positive definite; a moving joint that only
//    moves massless bodies (e.g. a massless leaf on a revolute joint) is rejected at load time,
//    naming the joint. An <inertial> with mass <= 0, a non positive-definite rotational inertia
//    or one violating the triangle inequality is rejected, naming the link.
//
//  Every algorithm takes the model and a data object made by make_data(model); once the data is
//  made, the algorithms listed as "no allocation" never touch the heap. A RobotModel is immutable
//  and may be shared between threads; use one RobotData per thread. Loading swaps urdfdom's
//  console_bridge output handler for the duration of the parse (do not load concurrently).
//  Preconditions (e.g. "after forward_kinematics(q, v)") mean: data must hold that pass for the
//  same q (and v); drift/velocity queries throw std::logic_error if the last pass had no v.
//  Wrong vector/matrix sizes throw std::invalid_argument, bad frame indices std::out_of_range.
// ---------------------------------------------------------------------------------------------
#pragma once

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <cstdint>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include "foothold/model/spatial.hpp"

namespace foothold::model {

/// Thrown for any malformed model description (message names the file, link and/or joint).
class ModelError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

enum class JointType { Revolute, Continuous, Prismatic };

/// One actuated (1-DoF) joint.
struct JointInfo {
  std::string name;
  JointType type = JointType::Revolute;
  int body = -1;  ///< index of the body this joint moves (== joint index + 1)
  int idx_q = -1;
  int idx_v = -1;
  double lower_position = 0.0;  ///< -inf for continuous joints
  double upper_position = 0.0;  ///< +inf for continuous joints
  double velocity_limit = 0.0;  ///< URDF <limit velocity>, +inf if absent/zero for continuous
  double effort_limit = 0.0;    ///< URDF <limit effort>, +inf if absent/zero for continuous
};

/// A rigid body of the model (after merging fixed joints).
struct Body {
  std::string name;                 ///< URDF link that defines the body frame
  int parent = -1;                  ///< parent body index, -1 for the base
  int joint = -1;                   ///< index of the joint moving it (-1 for the base)
  SE3 joint_placement;              ///< joint frame in the parent body frame at joint position 0
  JointType joint_type = JointType::Revolute;
  Eigen::Vector3d axis = Eigen::Vector3d::UnitZ();  ///< unit joint axis in the body (joint) frame
  Inertia inertia;                  ///< merged inertia, body frame
};

enum class FrameType { Link, FixedJoint, Joint };

/// A named frame rigidly attached to a body.
struct Frame {
  std::string name;
  FrameType type = FrameType::Link;
  int body = 0;
  SE3 placement;  ///< frame in its body's frame
};

using FrameIndex = int;

/// Frame of expression of frame Jacobians, velocities and drifts.
enum class ReferenceFrame {
  Local,              ///< frame axes, about the frame origin (body-fixed twist)
  LocalWorldAligned,  ///< world axes, linear part = velocity of the frame origin
};

/// Immutable kinematic/inertial description. Build with from_urdf_file / from_urdf_string.
class RobotModel {
 public:
  /// Parse a URDF file. Throws ModelError (message contains the file name).
  static RobotModel from_urdf_file(const std::string& path);
  /// Parse URDF XML text; source_name is used in error messages.
  static RobotModel from_urdf_string(const std::string& xml, const std::string& source_name = "<string>");

  const std::string& name() const { return name_; }
  int nq() const { return 7 + nj(); }
  int nv() const { return 6 + nj(); }
  int nj() const { return static_cast<int>(joints_.size()); }
  int nbodies() const { return static_cast<int>(bodies_.size()); }
  int nframes() const { return static_cast<int>(frames_.size()); }
  double total_mass() const { return total_mass_; }
  const Eigen::Vector3d& gravity() const { return gravity_; }

  const std::vector<Body>& bodies() const { return bodies_; }
  const std::vector<JointInfo>& joints() const { return joints_; }
  const std::vector<Frame>& frames() const { return frames_; }
  const std::vector<std::string>& joint_names() const { return joint_names_; }

  /// Frame index by name (links first, then fixed joints, then moving joints on name clashes).
  /// Throws ModelError if absent.
  FrameIndex frame_index(const std::string& name) const;
  bool has_frame(const std::string& name) const;
  /// Actuated joint index by name (throws if absent).
  int joint_index(const std::string& name) const;

  /// Position/velocity/effort limits in actuated-joint order (size nj).
  Eigen::VectorXd lower_position_limits() const;
  Eigen::VectorXd upper_position_limits() const;
  Eigen::VectorXd velocity_limits() const;
  Eigen::VectorXd effort_limits() const;

  /// Bodies on the path from `body` up to the base, inclusive, ordered body, parent, ..., 0.
  const std::vector<int>& support_chain(int body) const { return support_[static_cast<std::size_t>(body)]; }

 private:
  friend class ModelBuilder;
  RobotModel() = default;

  std::string name_;
  std::vector<Body> bodies_;
  std::vector<JointInfo> joints_;
  std::vector<Frame> frames_;
  std::vector<std::string> joint_names_;
  std::vector<std::vector<int>> support_;
  double total_mass_ = 0.0;
  Eigen::Vector3d gravity_{0.0, 0.0, -9.81};
};

/// Preallocated work space and results. Sizes fixed by make_data(model).
struct RobotData {
  // --- kinematics (forward_kinematics) ---
  std::vector<SE3> liMi;                    ///< body i in parent body frame
  std::vector<SE3> oMi;                     ///< body i in world
  std::vector<SE3> oMf;                     ///< frame f in world
  std::vector<Eigen::Vector3d> world_axis;  ///< joint axis of body i in world axes
  std::vector<Motion> v;                    ///< body twists, body frame
  std::vector<Motion> a;                    ///< body accelerations for vdot = 0, body frame
  bool has_velocity = false;                ///< last forward_kinematics got v

  // --- centre of mass ---
  std::vector<double> subtree_mass;
  std::vector<Eigen::Vector3d> subtree_com;  ///< world, of subtree rooted at body i
  Eigen::Vector3d com = Eigen::Vector3d::Zero();
  Eigen::Vector3d com_drift = Eigen::Vector3d::Zero();
  Eigen::Matrix<double, 3, Eigen::Dynamic> Jcom;

  // --- dynamics ---
  std::vector<Inertia> Ycrb;   ///< composite inertias (crba)
  std::vector<Motion> v_rnea;  ///< rnea twists
  std::vector<Motion> a_rnea;  ///< rnea accelerations (gravity included)
  std::vector<Force> f;        ///< rnea body wrenches
  Eigen::MatrixXd A;           ///< joint-space inertia (crba), full symmetric nv x nv
  Eigen::VectorXd b;           ///< bias (nonlinear_effects), nv
  Eigen::VectorXd g;           ///< generalized gravity, nv
  Eigen::VectorXd tau;         ///< rnea result, nv
  Eigen::VectorXd vdot;        ///< forward_dynamics result, nv
  Eigen::LLT<Eigen::MatrixXd> A_llt;
  Eigen::VectorXd zero_nv;  ///< scratch zeros
};

RobotData make_data(const RobotModel& model);

/// `values` with one entry per joint: as is when it has `joints` entries, repeated when it has
/// one; otherwise std::invalid_argument naming `name`.
std::vector<double> per_joint_values(const std::vector<double>& values, std::size_t joints, const char* name);

/// The URDF model with each joint's reflected rotor inertia (armature, kg m^2: one value, or one
/// per joint in model order) added to its child link as a massless disk about the joint axis (I
/// along it, I/2 across). The plant and the controllers load the robot through it so that both
/// see the same inertia matrix. Throws std::invalid_argument naming the file and joint.
RobotModel load_with_rotor_inertia(const std::string& urdf_path, const std::vector<double>& rotor_inertia);

/// What a URDF says of each joint's drive, one value per joint in model order, 0 where it says
/// nothing: the viscous damping of `<joint><dynamics damping="..."/>` (N m s/rad), and the
/// reflected rotor inertia of the joint's `<transmission>`, Drake's convention: in its
/// `<actuator>`, `<drake:rotor_inertia value="..."/>` (kg m^2) times the square of
/// `<drake:gear_ratio value="..."/>` (1 when absent). The plant and the controllers read it
/// when their `joint_damping` / `rotor_inertia` parameters are not set, so the numbers live
/// once, beside the links. Throws std::invalid_argument naming the file, line and joint (a
/// negative or non-finite value, a transmission of an unknown joint).
struct JointDrives {
  std::vector<double> damping;
  std::vector<double> rotor_inertia;
};
JointDrives joint_drives_from_urdf(const std::string& urdf_path);
/// The drives a component uses: its `damping` / `rotor_inertia` parameters where they are set
/// (one value or one per joint), the URDF's (joint_drives_from_urdf) where they are empty.
JointDrives joint_drives(const std::string& urdf_path, const std::vector<double>& damping,
                         const std::vector<double>& rotor_inertia);

// ---------------------------------------------------------------------------------------------
// Configuration space
// ---------------------------------------------------------------------------------------------
/// Base at the origin, identity orientation, joints at 0 (clamped into their limits).
Eigen::VectorXd neutral_configuration(const RobotModel& model);
/// Seeded random configuration: base position uniform in [-1, 1]^3, orientation uniform on
/// SO(3), joints uniform in [lower, upper] ([-pi, pi] for unbounded joints).
Eigen::VectorXd random_configuration(const RobotModel& model, std::mt19937_64& rng);
/// Seeded random vector uniform in [-scale, scale]^nv.
Eigen::VectorXd random_velocity(const RobotModel& model, std::mt19937_64& rng, double scale = 1.0);

/// q_out = q (+) v*dt: the base follows the constant body twist (v_lin, w) for dt
/// (SE(3) exponential, quaternion exponential for the rotation), joints q + v dt.
/// q: nq, v: nv, q_out: nq (may alias q). No allocation.
void integrate(const RobotModel& model, const Eigen::Ref<const Eigen::VectorXd>& q,
               const Eigen::Ref<const Eigen::VectorXd>& v, double dt, Eigen::Ref<Eigen::VectorXd> q_out);
Eigen::VectorXd integrate(const RobotModel& model, const Eigen::Ref<const Eigen::VectorXd>& q,
                          const Eigen::Ref<const Eigen::VectorXd>& v, double dt);
/// v (size nv) such that integrate(q0, v, 1) == q1 (SE(3) logarithm for the base; continuous
/// joints take the shortest way round, i.e. equality holds modulo 2 pi for them).
Eigen::VectorXd difference(const RobotModel& model, const Eigen::Ref<const Eigen::VectorXd>& q0,
                           const Eigen::Ref<const Eigen::VectorXd>& q1);
/// Base placement (world <- base) encoded by q.
SE3 base_placement(const Eigen::Ref<const Eigen::VectorXd>& q);

// ---------------------------------------------------------------------------------------------
// Kinematics (no allocation)
// ---------------------------------------------------------------------------------------------
/// Placements: data.liMi, data.oMi, data.oMf, data.world_axis.  q: nq.
void forward_kinematics(const RobotModel& model, RobotData& data, const Eigen::Ref<const Eigen::VectorXd>& q);
/// Placements + body twists data.v + body accelerations data.a for vdot = 0 (drift terms).
/// q: nq, v: nv.
void forward_kinematics(const RobotModel& model, RobotData& data, const Eigen::Ref<const Eigen::VectorXd>& q,
                        const Eigen::Ref<const Eigen::VectorXd>& v);

/// World placement of a frame (after forward_kinematics).
const SE3& frame_placement(const RobotData& data, FrameIndex frame);
/// Frame twist [linear; angular] (after forward_kinematics(q, v)).
Motion frame_velocity(const RobotModel& model, const RobotData& data, FrameIndex frame, ReferenceFrame rf);

/// 6 x nv frame Jacobian J with [v_frame; w_frame] = J v in the rf convention (after
/// forward_kinematics(q)). Every entry of J is written.
void frame_jacobian(const RobotModel& model, const RobotData& data, FrameIndex frame, ReferenceFrame rf,
                    Eigen::Ref<Eigen::MatrixXd> J);
/// Drift Jdot v = d/dt (J v) at vdot = 0 in the rf convention (after forward_kinematics(q, v)):
///  * LocalWorldAligned: [classical (non-spatial) acceleration of the frame origin, i.e.
///    includes the w x v term; angular acceleration], world axes. This is d^2/dt^2 of the world
///    position of the origin / d/dt of world angular velocity.
///  * Local: the spatial acceleration of the frame in its own axes (d/dt of the local twist
///    components; no w x v term).
Vector6d frame_drift(const RobotModel& model, const RobotData& data, FrameIndex frame, ReferenceFrame rf);

/// 3 x nv Jacobian of the world velocity of the point p_local (coordinates in the frame).
void point_jacobian(const RobotModel& model, const RobotData& data, FrameIndex frame,
                    const Eigen::Vector3d& p_local, Eigen::Ref<Eigen::MatrixXd> J);
/// Classical world acceleration of the point for vdot = 0 (after forward_kinematics(q, v)).
Eigen::Vector3d point_drift(const RobotModel& model, const RobotData& data, FrameIndex frame,
                            const Eigen::Vector3d& p_local);

/// World CoM -> data.com (after forward_kinematics(q)).
const Eigen::Vector3d& center_of_mass(const RobotModel& model, RobotData& data);
/// CoM Jacobian (3 x nv) -> data.Jcom, also updates data.com (after forward_kinematics(q)).
const Eigen::Matrix<double, 3, Eigen::Dynamic>& com_jacobian(const RobotModel& model, RobotData& data);
/// CoM classical acceleration at vdot = 0 -> data.com_drift (after forward_kinematics(q, v)).
const Eigen::Vector3d& com_drift(const RobotModel& model, RobotData& data);

// ---------------------------------------------------------------------------------------------
// Dynamics (no allocation)
// ---------------------------------------------------------------------------------------------
/// Joint-space inertia matrix A(q) (nv x nv, full symmetric) by CRBA -> data.A. q: nq.
const Eigen::MatrixXd& crba(const RobotModel& model, RobotData& data, const Eigen::Ref<const Eigen::VectorXd>& q);
/// Inverse dynamics tau = A vdot + b by RNEA (gravity included) -> data.tau. q: nq, v, vdot: nv.
const Eigen::VectorXd& rnea(const RobotModel& model, RobotData& data, const Eigen::Ref<const Eigen::VectorXd>& q,
                            const Eigen::Ref<const Eigen::VectorXd>& v, const Eigen::Ref<const Eigen::VectorXd>& vdot);
/// Bias b(q, v) = Coriolis + centrifugal + gravity = rnea(q, v, 0) -> data.b.
const Eigen::VectorXd& nonlinear_effects(const RobotModel& model, RobotData& data,
                                         const Eigen::Ref<const Eigen::VectorXd>& q,
                                         const Eigen::Ref<const Eigen::VectorXd>& v);
/// Generalized gravity g(q) = rnea(q, 0, 0) -> data.g.
const Eigen::VectorXd& generalized_gravity(const RobotModel& model, RobotData& data,
                                           const Eigen::Ref<const Eigen::VectorXd>& q);
/// vdot = A^-1 (tau_generalized - b) via Cholesky of A -> data.vdot (also refreshes data.A, data.b).
/// tau_generalized: nv (S^T tau + J^T f, assembled by the caller).
const Eigen::VectorXd& forward_dynamics(const RobotModel& model, RobotData& data,
                                        const Eigen::Ref<const Eigen::VectorXd>& q,
                                        const Eigen::Ref<const Eigen::VectorXd>& v,
                                        const Eigen::Ref<const Eigen::VectorXd>& tau_generalized);

/// Kinetic energy 1/2 v^T A v computed from body twists (independent of crba). Allocation free.
double kinetic_energy(const RobotModel& model, RobotData& data, const Eigen::Ref<const Eigen::VectorXd>& q,
                      const Eigen::Ref<const Eigen::VectorXd>& v);

}  // namespace foothold::model
