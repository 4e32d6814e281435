// dynamic_task_stack: the stack of tasks of the paper on the decoupled dynamics, as an HQP
// problem for a solver component (hqp_cascade). This first version holds the robot standing
// on both feet: levels (7) dynamics, (3) unilateral normal forces with a linearised friction
// pyramid and the torque limits, CoM x/y, waist z + roll + pitch, posture. Walking (swing
// foot, contact changes, foot extremes) is not wired yet.
//
// Ports:   robot_state (in, RobotState)  ->  hqp_problem (out, HqpProblem)
// Variables x = [u; f] (eq. 6-7); the output maps are eq. (8) (torques) and eq. (10)
// (accelerations), so the solver publishes the joint command itself.
#include <cmath>
#include <sstream>
#include <stdexcept>

#include "foothold/model/robot_model.hpp"
#include "foothold/plugin.hpp"
#include "foothold/stack/decoupled_dynamics.hpp"
#include "foothold/stack/tasks.hpp"

namespace foothold::components {

class DynamicTaskStack final : public Component {
 public:
  void declare(Declarations& d) override {
    d.input(state_in_, "robot_state");
    d.output(problem_out_, "hqp_problem");
    d.parameter("robot", robot_, "sim/robots/hrp2/hrp2.urdf", "URDF of the robot");
    d.parameter("feet", feet_, "RLEG_LINK5 LLEG_LINK5", "foot links (the second mirrors the first)");
    d.parameter("waist", waist_, "BODY", "waist link");
    d.parameter("sole_corners", corners_, {0.11, 0.07, -0.08, 0.07, -0.08, -0.045, 0.11, -0.045},
                "sole corners of the first foot, x y pairs in its frame, m", {-1.0, 1.0}, 8);
    d.parameter("sole_height", sole_height_, -0.105, "z of the sole in the foot frame, m", {-1.0, 1.0});
    d.parameter("kp_com", kp_com_, 10.0, "CoM task gain, 1/s^2 (paper: 10)", {1e-3, 1e5});
    d.parameter("kp_waist", kp_waist_, 1000.0, "waist task gain, 1/s^2 (paper: 1000)", {1e-3, 1e6});
    d.parameter("kv_posture", kv_posture_, 20.0, "posture damping Kv, 1/s (Kp = Kv^2 / 4)", {0.0, 1e4});
    d.parameter("posture", posture_, {}, "reference joint angles, rad (empty: the first measured)",
                {-10.0, 10.0});
    d.parameter("friction", friction_, 0.6,
                "Coulomb coefficient of the linearised friction cone (4-sided pyramid per point; "
                "0: normal forces only, as in the paper)", {0.0, 5.0});
    d.parameter("torque_limits", torque_limits_, true, "torque limits of the URDF as inequality rows");
  }

  void configure(const ConfigureContext& context) override {
    model_ = std::make_unique<model::RobotModel>(
        model::RobotModel::fromUrdfFile(context.resolve_path(robot_)));
    data_ = model::make_data(*model_);
    std::istringstream words(feet_);
    foot_frames_.clear();
    sole_.clear();
    for (std::string name; words >> name;) {
      if (!model_->hasFrame(name))
        throw std::invalid_argument("parameter 'feet': no link '" + name + "' in " + robot_);
      foot_frames_.push_back(model_->frameIndex(name));
    }
    if (foot_frames_.size() != 2) throw std::invalid_argument("parameter 'feet': give two links");
    if (!model_->hasFrame(waist_)) throw std::invalid_argument("parameter 'waist': no link '" + waist_ + "'");
    waist_frame_ = model_->frameIndex(waist_);
    for (int i = 0; i < 4; ++i) sole_.emplace_back(corners_[2 * i], corners_[2 * i + 1], sole_height_);
    if (!posture_.empty() && static_cast<int>(posture_.size()) != model_->nj())
      throw std::invalid_argument("parameter 'posture' has " + std::to_string(posture_.size()) +
                                  " values, the robot " + std::to_string(model_->nj()) + " joints");
    have_reference_ = false;
    const int nv = model_->nv();
    q_.setZero(model_->nq());
    v_.setZero(nv);
    contacts_.assign(2, stack::ContactBody{});
    for (auto& c : contacts_) c.jacobian.resize(6, nv);
    J_.resize(6, nv);
  }

  UpdateStatus update(const Tick&) noexcept override {
    const msg::RobotState* state = state_in_.get();
    if (!state || !state_in_.fresh()) return UpdateStatus::ok;
    try {
      build(*state);
    } catch (const std::exception& error) {
      report("task stack: %s", error.what());
      return UpdateStatus::error;
    }
    problem_out_.publish();
    return UpdateStatus::ok;
  }

 private:
  void read_state(const msg::RobotState& s) {
    const int nj = model_->nj();
    if (static_cast<int>(s.joint_position().size()) != nj)
      throw std::invalid_argument("robot_state has " + std::to_string(s.joint_position().size()) +
                                  " joints, the model " + std::to_string(nj));
    const auto& p = s.base_pose().position();
    const auto& o = s.base_pose().orientation();   // (w, x, y, z)
    const Eigen::Quaterniond quat(o[0], o[1], o[2], o[3]);
    q_.head<3>() << p[0], p[1], p[2];
    q_.segment<4>(3) << o[1], o[2], o[3], o[0];
    // The message's base twist is in world axes; the model's is in the base frame.
    const Eigen::Matrix3d Rt = quat.normalized().toRotationMatrix().transpose();
    const auto& lv = s.base_linear_velocity();
    const auto& av = s.base_angular_velocity();
    v_.head<3>() = Rt * Eigen::Vector3d(lv[0], lv[1], lv[2]);
    v_.segment<3>(3) = Rt * Eigen::Vector3d(av[0], av[1], av[2]);
    for (int j = 0; j < nj; ++j) {
      q_[7 + j] = s.joint_position()[static_cast<std::size_t>(j)];
      v_[6 + j] = s.joint_velocity()[static_cast<std::size_t>(j)];
    }
  }

  void build(const msg::RobotState& s) {
    read_state(s);
    const int nv = model_->nv(), nj = model_->nj();
    model::forward_kinematics(*model_, data_, q_, v_);
    const Eigen::MatrixXd& A = model::crba(*model_, data_, q_);
    const Eigen::VectorXd& b = model::nonlinear_effects(*model_, data_, q_, v_);
    for (std::size_t f = 0; f < 2; ++f) {
      auto& c = contacts_[f];
      model::frame_jacobian(*model_, data_, foot_frames_[f], model::ReferenceFrame::LocalWorldAligned, c.jacobian);
      c.drift = model::frame_drift(*model_, data_, foot_frames_[f], model::ReferenceFrame::LocalWorldAligned);
      c.angular_velocity = model::frame_velocity(*model_, data_, foot_frames_[f],
                                                 model::ReferenceFrame::LocalWorldAligned).angular;
      const Eigen::Matrix3d R = model::frame_placement(data_, foot_frames_[f]).rotation;
      c.points.clear();
      const double mirror = f == 0 ? 1.0 : -1.0;
      for (const auto& p : sole_) c.points.push_back(R * Eigen::Vector3d(p.x(), mirror * p.y(), p.z()));
    }
    dynamics_.compute(A, b, contacts_);
    const Eigen::Vector3d com = model::center_of_mass(*model_, data_);
    const auto& Jcom = model::com_jacobian(*model_, data_);
    const Eigen::Vector3d com_drift = model::com_drift(*model_, data_);
    const model::SE3& waist = model::frame_placement(data_, waist_frame_);
    if (!have_reference_) {
      com_reference_ = com;
      waist_height_ = waist.translation.z();
      posture_reference_ = posture_.empty() ? Eigen::VectorXd(q_.tail(nj))
                                            : Eigen::Map<const Eigen::VectorXd>(posture_.data(), nj).eval();
      have_reference_ = true;
    }
    const int nu = dynamics_.motion_dimension(), nf = dynamics_.contact_dimension();
    const int n = nu + nf;
    msg::HqpProblem& out = problem_out_.sample();
    out.num_variables(static_cast<std::uint32_t>(n));
    out.levels().clear();
    out.a().clear();
    out.lower().clear();
    out.upper().clear();
    out.equality().clear();
    auto add_level = [&out](const char* name) {
      msg::HqpLevel level;
      level.name(name);
      level.first_row(static_cast<std::uint32_t>(out.lower().size()));
      level.row_count(0);
      level.damping(0.0);
      out.levels().push_back(level);
    };
    auto add_row = [&out, n](const Eigen::RowVectorXd& row_u, const Eigen::RowVectorXd& row_f,
                             double lower, double upper) {
      for (Eigen::Index j = 0; j < row_u.size(); ++j) out.a().push_back(row_u[j]);
      for (Eigen::Index j = 0; j < row_f.size(); ++j) out.a().push_back(row_f[j]);
      (void)n;
      out.lower().push_back(lower);
      out.upper().push_back(upper);
      out.equality().push_back(lower == upper);
      out.levels().back().row_count(out.levels().back().row_count() + 1);
    };
    const Eigen::RowVectorXd no_f = Eigen::RowVectorXd::Zero(nf), no_u = Eigen::RowVectorXd::Zero(nu);
    // (7) the torque-free dynamics rows.
    Eigen::MatrixXd M_u, M_f, M;
    Eigen::VectorXd rhs;
    dynamics_.dynamics_rows(M_u, M_f, rhs);
    add_level("dynamics");
    for (int i = 0; i < 6; ++i) add_row(M_u.row(i), M_f.row(i), rhs[i], rhs[i]);
    // (3) unilateral normal forces: the ground pushes (normal z on flat ground), inside a
    // linearised friction pyramid |f_t| <= mu f_n, and the torques of eq. (8) within limits.
    constexpr double inf = std::numeric_limits<double>::infinity();
    add_level("contact_and_limits");
    for (int p = 0; p < nf / 3; ++p) {
      Eigen::RowVectorXd row = no_f;
      row[3 * p + 2] = 1.0;
      add_row(no_u, row, 0.0, inf);
      if (friction_ > 0.0) {
        for (int axis = 0; axis < 2; ++axis) {
          for (double sign : {1.0, -1.0}) {
            Eigen::RowVectorXd cone = no_f;   // sign f_t - mu f_n <= 0
            cone[3 * p + axis] = sign;
            cone[3 * p + 2] = -friction_;
            add_row(no_u, cone, -inf, 0.0);
          }
        }
      }
    }
    if (torque_limits_) {
      Eigen::VectorXd tau0;
      Eigen::MatrixXd T_u, T_f;
      dynamics_.torque_map(tau0, T_u, T_f);
      for (int j = 0; j < nj; ++j) {
        const double limit = model_->joints()[static_cast<std::size_t>(j)].effort_limit;
        if (!(limit > 0.0) || !std::isfinite(limit)) continue;
        add_row(T_u.row(j), T_f.row(j), -limit - tau0[j], limit - tau0[j]);
      }
    }
    // CoM x, y (PD, critically damped).
    const double kv_com = 2 * std::sqrt(kp_com_);
    const Eigen::Vector3d com_velocity = Jcom * v_;
    add_level("com");
    {
      Eigen::VectorXd reference(2), drift(2);
      for (int k = 0; k < 2; ++k) {
        reference[k] = -kp_com_ * (com[k] - com_reference_[k]) - kv_com * com_velocity[k];
        drift[k] = com_drift[k];
      }
      dynamics_.task_rows(Jcom.topRows(2), drift, reference, M, rhs);
      for (int i = 0; i < 2; ++i) add_row(M.row(i), no_f, rhs[i], rhs[i]);
    }
    // Waist z, roll, pitch.
    model::frame_jacobian(*model_, data_, waist_frame_, model::ReferenceFrame::LocalWorldAligned, J_);
    const auto waist_drift = model::frame_drift(*model_, data_, waist_frame_, model::ReferenceFrame::LocalWorldAligned);
    const Eigen::Matrix<double, 6, 1> waist_velocity = J_ * v_;
    const Eigen::Matrix3d& R = waist.rotation;
    // Roll/pitch error: the tilt of the waist's z axis (world x, y components of z_waist x z).
    const Eigen::Vector3d tilt = R.col(2).cross(Eigen::Vector3d::UnitZ());
    const double kv_waist = 2 * std::sqrt(kp_waist_);
    add_level("waist");
    {
      Eigen::MatrixXd Jw(3, nv);
      Jw.row(0) = J_.row(2);
      Jw.row(1) = J_.row(3);
      Jw.row(2) = J_.row(4);
      Eigen::VectorXd drift(3), reference(3);
      drift << waist_drift[2], waist_drift[3], waist_drift[4];
      reference << -kp_waist_ * (waist.translation.z() - waist_height_) - kv_waist * waist_velocity[2],
          kp_waist_ * tilt.x() - kv_waist * waist_velocity[3],
          kp_waist_ * tilt.y() - kv_waist * waist_velocity[4];
      dynamics_.task_rows(Jw, drift, reference, M, rhs);
      for (int i = 0; i < 3; ++i) add_row(M.row(i), no_f, rhs[i], rhs[i]);
    }
    // Posture/damping on the actuated joints: qdd_a = -Kp (q - q_ref) - Kv qd, Kp = Kv^2 / 4.
    add_level("posture");
    {
      Eigen::VectorXd y0;
      Eigen::MatrixXd Y;
      dynamics_.acceleration_map(y0, Y);
      const double kp = 0.25 * kv_posture_ * kv_posture_;
      for (int j = 0; j < nj; ++j) {
        const double reference = -kp * (q_[7 + j] - posture_reference_[j]) - kv_posture_ * v_[6 + j];
        const double target = reference - y0[6 + j];
        add_row(Y.row(6 + j), no_f, target, target);
      }
    }
    // Output maps: eq. (8) torques, eq. (10) accelerations of the actuated joints.
    Eigen::VectorXd tau0, vdot0;
    Eigen::MatrixXd Y_u, Y_f, Y_a;
    dynamics_.torque_map(tau0, Y_u, Y_f);
    dynamics_.acceleration_map(vdot0, Y_a);
    out.output_kind(msg::OUTPUT_JOINT_EFFORT);
    out.output_size(static_cast<std::uint32_t>(nj));
    out.y0().assign(tau0.data(), tau0.data() + nj);
    out.y_matrix().clear();
    for (int i = 0; i < nj; ++i) {
      for (int j = 0; j < nu; ++j) out.y_matrix().push_back(Y_u(i, j));
      for (int j = 0; j < nf; ++j) out.y_matrix().push_back(Y_f(i, j));
    }
    out.output2_size(static_cast<std::uint32_t>(nj));
    out.y0_2().assign(vdot0.data() + 6, vdot0.data() + 6 + nj);
    out.y_matrix_2().clear();
    for (int i = 0; i < nj; ++i) {
      for (int j = 0; j < nu; ++j) out.y_matrix_2().push_back(Y_a(6 + i, j));
      for (int j = 0; j < nf; ++j) out.y_matrix_2().push_back(0.0);
    }
  }

  InputPort<msg::RobotState> state_in_;
  OutputPort<msg::HqpProblem> problem_out_;
  std::string robot_, feet_, waist_;
  std::vector<double> corners_, posture_;
  double sole_height_ = 0, kp_com_ = 0, kp_waist_ = 0, kv_posture_ = 0, friction_ = 0;
  bool torque_limits_ = true;
  std::unique_ptr<model::RobotModel> model_;
  model::RobotData data_;
  std::vector<model::FrameIndex> foot_frames_;
  model::FrameIndex waist_frame_ = 0;
  std::vector<Eigen::Vector3d> sole_;
  std::vector<stack::ContactBody> contacts_;
  stack::DecoupledDynamics dynamics_;
  Eigen::VectorXd q_, v_, posture_reference_;
  Eigen::MatrixXd J_;
  Eigen::Vector3d com_reference_ = Eigen::Vector3d::Zero();
  double waist_height_ = 0;
  bool have_reference_ = false;
};

}  // namespace foothold::components

FOOTHOLD_PLUGIN(foothold::components::DynamicTaskStack, "dynamic_task_stack",
                "stack of tasks on the decoupled dynamics (standing): robot_state -> hqp_problem")
