// URDF -> RobotModel: validation, fixed-joint merging, depth-first body numbering.
#include <console_bridge/console.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <map>
#include <set>
#include <sstream>
#include <urdf_model/model.h>
#include <urdf_parser/urdf_parser.h>

#include "foothold/model/robot_model.hpp"

namespace foothold::model {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

/// Records urdfdom's console_bridge messages so that they can be put into the exception.
class CapturingOutputHandler : public console_bridge::OutputHandler {
 public:
  void log(const std::string& text, console_bridge::LogLevel level, const char*, int) override {
    if (level >= console_bridge::CONSOLE_BRIDGE_LOG_WARN) {
      if (!messages.empty()) messages += "; ";
      messages += text;
    }
  }
  std::string messages;
};

SE3 toSE3(const urdf::Pose& pose) {
  double x = 0, y = 0, z = 0, w = 1;
  pose.rotation.getQuaternion(x, y, z, w);
  const Eigen::Quaterniond quat(w, x, y, z);
  return {quat.normalized().toRotationMatrix(), Eigen::Vector3d(pose.position.x, pose.position.y, pose.position.z)};
}

std::string jointTypeName(int type) {
  switch (type) {
    case urdf::Joint::REVOLUTE: return "revolute";
    case urdf::Joint::CONTINUOUS: return "continuous";
    case urdf::Joint::PRISMATIC: return "prismatic";
    case urdf::Joint::FLOATING: return "floating";
    case urdf::Joint::PLANAR: return "planar";
    case urdf::Joint::FIXED: return "fixed";
    default: return "unknown";
  }
}

}  // namespace

/// Builds a RobotModel from a parsed urdfdom model (friend of RobotModel).
class ModelBuilder {
 public:
  ModelBuilder(const urdf::ModelInterface& urdf, std::string source) : urdf_(urdf), source_(std::move(source)) {}

  RobotModel build() {
    model_.name_ = urdf_.getName();
    checkTree();
    for (const auto& [name, link] : urdf_.links_) checkInertial(*link);

    Body base;
    base.name = urdf_.getRoot()->name;
    model_.bodies_.push_back(base);
    visit(*urdf_.getRoot(), 0, SE3::Identity());

    for (const auto& joint : model_.joints_) model_.joint_names_.push_back(joint.name);
    model_.support_.resize(model_.bodies_.size());
    for (int i = 0; i < model_.nbodies(); ++i) {
      for (int j = i; j >= 0; j = model_.bodies_[static_cast<std::size_t>(j)].parent) {
        model_.support_[static_cast<std::size_t>(i)].push_back(j);
      }
    }
    model_.total_mass_ = 0.0;
    for (const auto& body : model_.bodies_) model_.total_mass_ += body.inertia.mass;
    checkMassMatrix();
    return std::move(model_);
  }

 private:
  [[noreturn]] void fail(const std::string& what) const { throw ModelError(source_ + ": " + what); }

  void checkTree() const {
    std::map<std::string, std::vector<std::string>> parents_of;  // child link -> joints
    for (const auto& [name, joint] : urdf_.joints_) parents_of[joint->child_link_name].push_back(name);
    for (const auto& [link, joints] : parents_of) {
      if (joints.size() > 1) {
        fail("link '" + link + "' has " + std::to_string(joints.size()) + " parent joints ('" + joints[0] + "' and '" +
             joints[1] + "'): the kinematic structure is not a tree");
      }
    }
    // Every link must be reachable from the root, otherwise it sits on a cycle.
    std::set<std::string> reached;
    std::vector<const urdf::Link*> stack{urdf_.getRoot().get()};
    while (!stack.empty()) {
      const urdf::Link* link = stack.back();
      stack.pop_back();
      if (!reached.insert(link->name).second) fail("link '" + link->name + "' is reached twice: cycle");
      for (const auto& child : link->child_links) stack.push_back(child.get());
    }
    for (const auto& [name, link] : urdf_.links_) {
      if (reached.count(name) == 0) {
        fail("link '" + name + "' is not connected to the root link '" + urdf_.getRoot()->name +
             "' (kinematic cycle or disconnected part)");
      }
    }
  }

  void checkInertial(const urdf::Link& link) const {
    if (!link.inertial) return;  // massless link, accepted (see header)
    const urdf::Inertial& in = *link.inertial;
    if (!(in.mass > 0.0) || !std::isfinite(in.mass)) {
      fail("link '" + link.name + "' has a non-positive mass (" + std::to_string(in.mass) + ")");
    }
    Eigen::Matrix3d I;
    I << in.ixx, in.ixy, in.ixz, in.ixy, in.iyy, in.iyz, in.ixz, in.iyz, in.izz;
    if (!I.allFinite()) fail("link '" + link.name + "' has a non-finite inertia");
    const Eigen::Vector3d eig = Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(I, Eigen::EigenvaluesOnly).eigenvalues();
    if (!(eig[0] > 0.0)) {
      std::ostringstream os;
      os << "link '" << link.name << "' has a rotational inertia that is not positive definite (eigenvalues "
         << eig.transpose() << ")";
      fail(os.str());
    }
    // Principal moments must satisfy I1 + I2 >= I3 (equality allowed: planar lamina).
    if (eig[0] + eig[1] < eig[2] * (1.0 - 1e-9)) {
      std::ostringstream os;
      os << "link '" << link.name << "' has a rotational inertia violating the triangle inequality (principal moments "
         << eig.transpose() << ")";
      fail(os.str());
    }
  }

  /// Adds link (attached to body at placement body_M_link), then recurses into its children.
  void visit(const urdf::Link& link, int body, const SE3& body_M_link) {
    model_.frames_.push_back({link.name, FrameType::Link, body, body_M_link});
    if (link.inertial) {
      const SE3 link_M_com = toSE3(link.inertial->origin);
      const urdf::Inertial& in = *link.inertial;
      Eigen::Matrix3d I;
      I << in.ixx, in.ixy, in.ixz, in.ixy, in.iyy, in.iyz, in.ixz, in.iyz, in.izz;
      const Inertia in_com_frame(in.mass, Eigen::Vector3d::Zero(), I);
      model_.bodies_[static_cast<std::size_t>(body)].inertia += in_com_frame.transformed(body_M_link * link_M_com);
    }
    for (const auto& joint_ptr : link.child_joints) {
      const urdf::Joint& joint = *joint_ptr;
      const urdf::LinkConstSharedPtr child = urdf_.getLink(joint.child_link_name);
      if (!child) fail("joint '" + joint.name + "' has a missing child link '" + joint.child_link_name + "'");
      const SE3 body_M_joint = body_M_link * toSE3(joint.parent_to_joint_origin_transform);
      switch (joint.type) {
        case urdf::Joint::FIXED:
          model_.frames_.push_back({joint.name, FrameType::FixedJoint, body, body_M_joint});
          visit(*child, body, body_M_joint);
          break;
        case urdf::Joint::REVOLUTE:
        case urdf::Joint::CONTINUOUS:
        case urdf::Joint::PRISMATIC: {
          const int new_body = model_.nbodies();
          Body b;
          b.name = child->name;
          b.parent = body;
          b.joint = model_.nj();
          b.joint_placement = body_M_joint;
          b.joint_type = joint.type == urdf::Joint::REVOLUTE     ? JointType::Revolute
                         : joint.type == urdf::Joint::CONTINUOUS ? JointType::Continuous
                                                                 : JointType::Prismatic;
          const Eigen::Vector3d axis(joint.axis.x, joint.axis.y, joint.axis.z);
          if (!(axis.norm() > 1e-12)) fail("joint '" + joint.name + "' has a zero axis");
          b.axis = axis.normalized();
          model_.bodies_.push_back(b);

          JointInfo info;
          info.name = joint.name;
          info.type = b.joint_type;
          info.body = new_body;
          info.idx_q = 7 + b.joint;
          info.idx_v = 6 + b.joint;
          if (b.joint_type == JointType::Continuous) {
            info.lower_position = -kInf;
            info.upper_position = kInf;
            info.velocity_limit = (joint.limits && joint.limits->velocity > 0) ? joint.limits->velocity : kInf;
            info.effort_limit = (joint.limits && joint.limits->effort > 0) ? joint.limits->effort : kInf;
          } else {
            if (!joint.limits) fail("joint '" + joint.name + "' has no <limit>");
            info.lower_position = joint.limits->lower;
            info.upper_position = joint.limits->upper;
            if (info.lower_position > info.upper_position) {
              fail("joint '" + joint.name + "' has lower limit > upper limit");
            }
            info.velocity_limit = joint.limits->velocity;
            info.effort_limit = joint.limits->effort;
          }
          model_.joints_.push_back(info);
          model_.frames_.push_back({joint.name, FrameType::Joint, new_body, SE3::Identity()});
          visit(*child, new_body, SE3::Identity());
          break;
        }
        default:
          fail("joint '" + joint.name + "' has unsupported type '" + jointTypeName(joint.type) +
               "' (only revolute, continuous, prismatic and fixed joints are allowed below the free-flyer root)");
      }
    }
  }

  /// A must be positive definite: reject joints that only move massless bodies, then run a
  /// non-pivoting Cholesky at the neutral configuration to name the first singular DoF.
  void checkMassMatrix() const {
    const auto& bodies = model_.bodies_;
    const int nb = model_.nbodies();
    std::vector<Inertia> subtree(bodies.size());
    for (int i = 0; i < nb; ++i) subtree[static_cast<std::size_t>(i)] = bodies[static_cast<std::size_t>(i)].inertia;
    for (int i = nb - 1; i > 0; --i) {
      const auto& body = bodies[static_cast<std::size_t>(i)];
      // Placement at q = 0 is enough for the structural (massless) test.
      subtree[static_cast<std::size_t>(body.parent)] += subtree[static_cast<std::size_t>(i)].transformed(body.joint_placement);
    }
    if (!(subtree[0].mass > 0.0)) fail("the robot has no mass");
    for (int i = 1; i < nb; ++i) {
      const auto& s = subtree[static_cast<std::size_t>(i)];
      if (s.mass <= 0.0 && s.inertia_com.norm() <= 0.0) {
        fail("joint '" + model_.joints_[static_cast<std::size_t>(bodies[static_cast<std::size_t>(i)].joint)].name +
             "' only moves massless links (child link '" + bodies[static_cast<std::size_t>(i)].name +
             "' has no inertial in its subtree): the mass matrix would be singular");
      }
    }
    RobotData data = make_data(model_);
    const Eigen::MatrixXd A = crba(model_, data, neutral_configuration(model_));
    Eigen::MatrixXd L = A;
    const double scale = A.diagonal().cwiseAbs().maxCoeff();
    for (int k = 0; k < L.rows(); ++k) {
      double pivot = L(k, k) - L.row(k).head(k).squaredNorm();
      if (!(pivot > 1e-12 * scale)) {
        const std::string dof = k < 3 ? "base translation" : k < 6 ? "base rotation"
                                                                  : "joint '" + model_.joints_[static_cast<std::size_t>(k - 6)].name + "'";
        fail("the mass matrix is singular at the neutral configuration along " + dof +
             " (massless bodies moved by this degree of freedom?)");
      }
      pivot = std::sqrt(pivot);
      L(k, k) = pivot;
      for (int r = k + 1; r < L.rows(); ++r) L(r, k) = (L(r, k) - L.row(r).head(k).dot(L.row(k).head(k))) / pivot;
    }
  }

  const urdf::ModelInterface& urdf_;
  std::string source_;
  RobotModel model_;
};

RobotModel RobotModel::from_urdf_string(const std::string& xml, const std::string& source_name) {
  CapturingOutputHandler capture;
  console_bridge::OutputHandler* previous = console_bridge::getOutputHandler();
  console_bridge::useOutputHandler(&capture);
  urdf::ModelInterfaceSharedPtr parsed;
  try {
    parsed = urdf::parseURDF(xml);
  } catch (const std::exception& e) {
    console_bridge::useOutputHandler(previous);
    throw ModelError(source_name + ": urdfdom failed: " + e.what());
  }
  console_bridge::useOutputHandler(previous);
  if (!parsed) {
    throw ModelError(source_name + ": urdfdom rejected the URDF: " +
                     (capture.messages.empty() ? std::string("(no message)") : capture.messages));
  }
  return ModelBuilder(*parsed, source_name).build();
}

RobotModel RobotModel::from_urdf_file(const std::string& path) {
  std::ifstream file(path);
  if (!file) throw ModelError(path + ": cannot open URDF file");
  std::stringstream text;
  text << file.rdbuf();
  return from_urdf_string(text.str(), path);
}

FrameIndex RobotModel::frame_index(const std::string& name) const {
  for (FrameType type : {FrameType::Link, FrameType::FixedJoint, FrameType::Joint}) {
    for (int f = 0; f < nframes(); ++f) {
      if (frames_[static_cast<std::size_t>(f)].type == type && frames_[static_cast<std::size_t>(f)].name == name) return f;
    }
  }
  throw ModelError("robot '" + name_ + "' has no frame named '" + name + "'");
}

bool RobotModel::has_frame(const std::string& name) const {
  return std::any_of(frames_.begin(), frames_.end(), [&](const Frame& f) { return f.name == name; });
}

int RobotModel::joint_index(const std::string& name) const {
  for (int j = 0; j < nj(); ++j) {
    if (joints_[static_cast<std::size_t>(j)].name == name) return j;
  }
  throw ModelError("robot '" + name_ + "' has no actuated joint named '" + name + "'");
}

namespace {
template <typename Getter>
Eigen::VectorXd collect(const std::vector<JointInfo>& joints, Getter get) {
  Eigen::VectorXd out(static_cast<Eigen::Index>(joints.size()));
  for (std::size_t j = 0; j < joints.size(); ++j) out[static_cast<Eigen::Index>(j)] = get(joints[j]);
  return out;
}
}  // namespace

Eigen::VectorXd RobotModel::lower_position_limits() const {
  return collect(joints_, [](const JointInfo& j) { return j.lower_position; });
}
Eigen::VectorXd RobotModel::upper_position_limits() const {
  return collect(joints_, [](const JointInfo& j) { return j.upper_position; });
}
Eigen::VectorXd RobotModel::velocity_limits() const {
  return collect(joints_, [](const JointInfo& j) { return j.velocity_limit; });
}
Eigen::VectorXd RobotModel::effort_limits() const {
  return collect(joints_, [](const JointInfo& j) { return j.effort_limit; });
}

}  // namespace foothold::model
