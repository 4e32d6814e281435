#include "foothold/stack/formulation.hpp"

#include <algorithm>
#include <stdexcept>

namespace foothold::stack {

Eigen::Block<Eigen::MatrixXd, 1, Eigen::Dynamic, false> LevelRows::new_row(double lower, double upper) {
  const Eigen::Index r = staged_++;
  if (r >= A_.rows()) throw std::logic_error("walking stack: level staging capacity exceeded");
  lower_[r] = lower;
  upper_[r] = upper;
  auto row = A_.row(r);
  row.setZero();
  return row;
}

void LevelRows::add_row(const Eigen::Ref<const Eigen::RowVectorXd, 0, Eigen::InnerStride<>>& row_u,
                        const Eigen::Ref<const Eigen::RowVectorXd, 0, Eigen::InnerStride<>>& row_f,
                        double lower, double upper) {
  auto row = new_row(lower, upper);
  row.head(row_u.size()) = row_u;
  if (row_f.size() > 0) row.tail(row_f.size()) = row_f;
}

void LevelRows::add_task(const Eigen::Ref<const Eigen::MatrixXd>& J, const Eigen::Ref<const Eigen::VectorXd>& drift,
                         const Eigen::Ref<const Eigen::VectorXd>& reference) {
  // Written straight into the level's rows: M u = rhs, the force columns zero.
  const Eigen::Index k = J.rows(), first = staged_;
  for (Eigen::Index i = 0; i < k; ++i) new_row(0.0, 0.0);
  if (rhs_.size() < k) rhs_.resize(k);
  auto rhs = rhs_.head(k);
  dynamics_->task_rows(J, drift, reference, A_.block(first, 0, k, dynamics_->motion_dimension()), rhs);
  lower_.segment(first, k) = rhs;
  upper_.segment(first, k) = rhs;
}

Formulation::Formulation() {
  levels_.reserve(8);
  pool_.reserve(8);
}

void Formulation::add_level(const std::string& name) {
  for (const auto& level : levels_)
    if (level.name == name) throw std::invalid_argument("formulation: level '" + name + "' exists already");
  levels_.push_back(Level{name, {}});
  levels_.back().tasks.reserve(8);
}

void Formulation::add_task(const std::string& level, StackTask& task) {
  for (const auto& l : levels_)
    if (std::find(l.tasks.begin(), l.tasks.end(), &task) != l.tasks.end())
      throw std::invalid_argument("formulation: task '" + task.name() + "' is in level '" + l.name + "' already");
  for (auto& l : levels_)
    if (l.name == level) {
      l.tasks.push_back(&task);
      return;
    }
  throw std::invalid_argument("formulation: no level '" + level + "' for task '" + task.name() + "'");
}

bool Formulation::remove_task(const StackTask& task) {
  for (auto& l : levels_) {
    auto found = std::find(l.tasks.begin(), l.tasks.end(), &task);
    if (found == l.tasks.end()) continue;
    l.tasks.erase(found);
    return true;
  }
  return false;
}

std::vector<std::string> Formulation::level_names() const {
  std::vector<std::string> names;
  for (const auto& level : levels_) names.push_back(level.name);
  return names;
}

void Formulation::build(const TaskContext& context, hqp::HqpProblem& problem) {
  rows_.dynamics_ = &context.dynamics;
  problem.num_variables = context.nu + context.nf;
  for (auto& level : problem.levels) pool_.push_back(std::move(level));
  problem.levels.clear();
  for (const auto& level : levels_) {
    const bool any = std::any_of(level.tasks.begin(), level.tasks.end(),
                                 [](const StackTask* task) { return task->active(); });
    if (!any) continue;
    begin_level(level.name, problem);
    for (StackTask* task : level.tasks)
      if (task->active()) task->write(context, rows_);
  }
  finish_level(problem);
}

void Formulation::begin_level(const std::string& name, hqp::HqpProblem& problem) {
  finish_level(problem);
  // Levels are taken from the pool of the previous ticks' levels: their names and matrices
  // keep their storage, so a tick with the same layout as the last one allocates nothing.
  // The level of the same name is taken (its sizes are likeliest to match).
  auto reused = std::find_if(pool_.begin(), pool_.end(),
                             [&name](const hqp::HqpLevel& level) { return level.name == name; });
  if (reused == pool_.end()) {
    if (pool_.empty()) pool_.emplace_back();
    reused = pool_.end() - 1;
  }
  problem.levels.push_back(std::move(*reused));
  pool_.erase(reused);
  problem.levels.back().name = name;
  // Rows are staged in buffers sized once per problem size, then copied into the level
  // (growing the level's matrix row by row would copy it at every row).
  const Eigen::Index capacity = 2 * problem.num_variables + 200;
  if (rows_.A_.rows() < capacity || rows_.A_.cols() != problem.num_variables) {
    rows_.A_.resize(capacity, problem.num_variables);
    rows_.lower_.resize(capacity);
    rows_.upper_.resize(capacity);
  }
  rows_.staged_ = 0;
}

void Formulation::finish_level(hqp::HqpProblem& problem) {
  if (problem.levels.empty()) return;
  hqp::HqpLevel& level = problem.levels.back();
  level.A = rows_.A_.topRows(rows_.staged_);
  level.lower = rows_.lower_.head(rows_.staged_);
  level.upper = rows_.upper_.head(rows_.staged_);
}

}  // namespace foothold::stack
