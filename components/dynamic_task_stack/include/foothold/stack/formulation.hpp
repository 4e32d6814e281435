// The formulation of the stack of tasks: the ordered levels of the hierarchical QP and the
// tasks each level holds (the shape of TSID's InverseDynamicsFormulation and of soth's
// stages). Every tick each active task writes its rows into its level, in the order the tasks
// were added; a level none of whose tasks is active is left out of the problem. Tasks are
// added, removed, activated and retargeted by their owner (the walking supervisor decides
// which, walking_supervisor.hpp); the formulation only orders and assembles.
//
// The rows live in preallocated staging storage and the levels of the previous ticks are
// reused, so a tick whose layout matches the previous one allocates nothing.
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>

#include "foothold/hqp/problem.hpp"
#include "foothold/model/robot_model.hpp"
#include "foothold/stack/decoupled_dynamics.hpp"

namespace foothold::stack {

/// The maps of the decoupled dynamics that tasks and outputs share in one tick (section II):
/// the rows of eq. (7), the torque map of eq. (8) and the acceleration map of eq. (10).
struct DynamicsMaps {
  Eigen::MatrixXd dynamics_u, dynamics_f;   ///< eq. (7): [M_u M_f] x = dynamics_rhs
  Eigen::VectorXd dynamics_rhs;
  Eigen::VectorXd tau0;                     ///< eq. (8): tau = tau0 + [T_u T_f] x
  Eigen::MatrixXd torque_u, torque_f;
  Eigen::VectorXd qdd0;                     ///< eq. (10): qdd = qdd0 + M u (all nv rows)
  Eigen::MatrixXd acceleration_u;

  void compute(const DecoupledDynamics& dynamics) {
    dynamics.dynamics_rows(dynamics_u, dynamics_f, dynamics_rhs);
    dynamics.torque_map(tau0, torque_u, torque_f);
    dynamics.acceleration_map(qdd0, acceleration_u);
  }
};

/// What a task reads at one tick to write its rows.
struct TaskContext {
  double time;
  const model::RobotModel& model;
  model::RobotData& data;            ///< after forward kinematics; the model calls fill caches
  const Eigen::VectorXd& q;
  const Eigen::VectorXd& v;
  const DecoupledDynamics& dynamics;
  const DynamicsMaps& maps;
  int nu;                            ///< dim u
  int nf;                            ///< 3 x contact points in the solver
};

/// The rows of the level being built, as the tasks write them.
class LevelRows {
 public:
  /// A zero row with its bounds, to fill in.
  Eigen::Block<Eigen::MatrixXd, 1, Eigen::Dynamic, false> new_row(double lower, double upper);
  /// The row [row_u row_f] with its bounds.
  void add_row(const Eigen::Ref<const Eigen::RowVectorXd, 0, Eigen::InnerStride<>>& row_u,
               const Eigen::Ref<const Eigen::RowVectorXd, 0, Eigen::InnerStride<>>& row_f,
               double lower, double upper);
  /// Eq. (11): the task J qdd + drift = reference written as equality rows M u = rhs through
  /// the decoupled dynamics (the force columns stay zero).
  void add_task(const Eigen::Ref<const Eigen::MatrixXd>& J, const Eigen::Ref<const Eigen::VectorXd>& drift,
                const Eigen::Ref<const Eigen::VectorXd>& reference);

 private:
  friend class Formulation;
  const DecoupledDynamics* dynamics_ = nullptr;
  Eigen::MatrixXd A_;
  Eigen::VectorXd lower_, upper_, rhs_ = Eigen::VectorXd(6);
  Eigen::Index staged_ = 0;
};

/// A task of the stack: one named feature whose rows go into one level.
class StackTask {
 public:
  explicit StackTask(std::string name) : name_(std::move(name)) {}
  virtual ~StackTask() = default;
  StackTask(const StackTask&) = delete;
  StackTask& operator=(const StackTask&) = delete;

  const std::string& name() const { return name_; }
  /// Whether it writes rows this tick.
  bool active() const { return active_; }
  void set_active(bool active) { active_ = active; }
  virtual void write(const TaskContext& context, LevelRows& rows) = 0;

 private:
  std::string name_;
  bool active_ = true;
};

class Formulation {
 public:
  Formulation();
  /// Appends a level below those already there. Throws if the name is taken.
  void add_level(const std::string& name);
  /// Adds `task` (kept by reference: it must outlive the formulation) after the tasks of
  /// `level`. Throws if there is no such level or the task is already in the formulation.
  void add_task(const std::string& level, StackTask& task);
  /// Removes `task` from its level; false if it was not in the formulation.
  bool remove_task(const StackTask& task);
  /// The levels' names, highest priority first.
  std::vector<std::string> level_names() const;

  /// Fills `problem` (num_variables = nu + nf): for each level with an active task, the
  /// rows of its active tasks in order.
  void build(const TaskContext& context, hqp::HqpProblem& problem);

 private:
  struct Level {
    std::string name;
    std::vector<StackTask*> tasks;
  };
  void begin_level(const std::string& name, hqp::HqpProblem& problem);
  void finish_level(hqp::HqpProblem& problem);

  std::vector<Level> levels_;
  std::vector<hqp::HqpLevel> pool_;   // the previous ticks' levels, reused
  LevelRows rows_;
};

}  // namespace foothold::stack
