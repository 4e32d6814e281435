// The HQP solver components: read an HqpProblem, solve it, publish the HqpSolution and,
// when the problem carries an output map y = y0 + Y x, the JointCommand y (effort and/or
// acceleration). They know nothing about robots: the task stack puts the physics into the
// problem (eqs. 7, 3, 11 of the paper) and into the output map (eqs. 8 and 10).
//
// Ports:   hqp_problem (in, HqpProblem)  ->  hqp_solution (out, HqpSolution)
//                                        ->  joint_command (out, JointCommand)
// The warm start (previous active sets) is kept across ticks and handed over at a runtime
// swap between implementations (save_state/restore_state), so a swapped-in solver starts
// warm.
#pragma once

#include <chrono>
#include <cmath>
#include <cstring>
#include <limits>

#include "foothold/hqp/hqp_solver.hpp"
#include "foothold/plugin.hpp"

namespace foothold::components {

template <class Solver>
class HqpSolverComponent final : public Component {
 public:
  void declare(Declarations& d) override {
    d.input(problem_in_, "hqp_problem");
    d.output(solution_out_, "hqp_solution");
    d.output(command_out_, "joint_command");
    d.parameter("max_variables", max_variables_, 160, "largest problem size handled without "
                "allocation", {1, 160});
    d.parameter("max_rows", max_rows_, 320, "largest total row count handled without allocation",
                {1, 320});
    d.parameter("warm_start", warm_start_, true, "start each solve from the previous active sets");
  }

  void configure(const ConfigureContext&) override {
    solver_.reset();
    problem_.num_variables = 0;
    problem_.levels.clear();
    problem_.levels.reserve(msg::MAX_HQP_LEVELS);
    have_previous_ = false;
  }

  void activate() override {
    solution_out_.preallocate([this](msg::HqpSolution& s) {
      s.x().reserve(msg::MAX_HQP_VARIABLES);
      s.levels().reserve(msg::MAX_HQP_LEVELS);
    });
    command_out_.preallocate([](msg::JointCommand& c) {
      c.effort().reserve(msg::MAX_JOINTS);
      c.acceleration().reserve(msg::MAX_JOINTS);
      c.position().reserve(msg::MAX_JOINTS);
      c.velocity().reserve(msg::MAX_JOINTS);
    });
  }

  UpdateStatus update(const Tick&) noexcept override {
    const msg::HqpProblem* in = problem_in_.get();
    if (!in || !problem_in_.fresh()) return UpdateStatus::ok;   // nothing new to solve
    msg::HqpSolution& out = solution_out_.sample();
    out.levels().clear();
    out.x().clear();
    if (!load(*in, out)) {
      out.status(msg::HQP_INVALID_INPUT);
      out.iterations(0);
      out.solve_time(0.0);
      solution_out_.publish();
      report("problem of tick %llu rejected: %s", static_cast<unsigned long long>(in->tick()),
             out.message().c_str());
      return UpdateStatus::warning;   // no command: the plant holds the last valid one
    }
    if (warm_start_ && have_previous_) solver_.set_warm_start(solution_);
    const auto start = std::chrono::steady_clock::now();
    solver_.solve(problem_, solution_);
    const std::chrono::duration<double> elapsed = std::chrono::steady_clock::now() - start;
    have_previous_ = solution_.status == hqp::HqpStatus::optimal;

    out.status(to_message(solution_.status));
    out.iterations(static_cast<std::uint32_t>(solution_.iterations));
    out.solve_time(elapsed.count());
    out.x().assign(solution_.x.data(), solution_.x.data() + solution_.x.size());
    for (const auto& level : solution_.levels) {
      msg::HqpLevelResult result;
      result.violation_norm(level.violation_norm);
      std::uint32_t active = 0;
      for (auto status : level.active_set) active += status != hqp::RowStatus::inactive;
      result.active_rows(active);
      out.levels().push_back(result);
    }
    out.message(solution_.message.substr(0, 255));
    solution_out_.publish();
    if (solution_.status != hqp::HqpStatus::optimal && solution_.status !=
                                                           hqp::HqpStatus::iteration_limit) {
      report("tick %llu: %s", static_cast<unsigned long long>(in->tick()),
             solution_.message.c_str());
      return UpdateStatus::warning;
    }
    publish_command(*in);
    return UpdateStatus::ok;
  }

  bool save_state(SavedState& state) const override {
    // The warm start: every level's active set, tagged so that any HQP component reads it.
    if (!have_previous_) return false;
    state.assign(kTag, kTag + sizeof kTag);
    for (const auto& level : solution_.levels) {
      const auto rows = static_cast<std::uint32_t>(level.active_set.size());
      const auto* bytes = reinterpret_cast<const std::uint8_t*>(&rows);
      state.insert(state.end(), bytes, bytes + sizeof rows);
      for (auto status : level.active_set) state.push_back(static_cast<std::uint8_t>(status));
    }
    return true;
  }

  bool restore_state(const SavedState& state) override {
    if (state.size() < sizeof kTag || std::memcmp(state.data(), kTag, sizeof kTag) != 0)
      return false;
    solution_.levels.clear();
    std::size_t at = sizeof kTag;
    while (at + sizeof(std::uint32_t) <= state.size()) {
      std::uint32_t rows;
      std::memcpy(&rows, state.data() + at, sizeof rows);
      at += sizeof rows;
      if (at + rows > state.size()) return false;
      hqp::HqpLevelSolution level;
      for (std::uint32_t i = 0; i < rows; ++i)
        level.active_set.push_back(static_cast<hqp::RowStatus>(state[at + i]));
      at += rows;
      solution_.levels.push_back(std::move(level));
    }
    have_previous_ = true;
    return true;
  }

 private:
  static constexpr char kTag[8] = {'h', 'q', 'p', 'w', 'a', 'r', 'm', '1'};

  static msg::HqpStatus to_message(hqp::HqpStatus status) {
    switch (status) {
      case hqp::HqpStatus::optimal: return msg::HQP_OPTIMAL;
      case hqp::HqpStatus::iteration_limit: return msg::HQP_ITERATION_LIMIT;
      case hqp::HqpStatus::invalid_input: return msg::HQP_INVALID_INPUT;
      case hqp::HqpStatus::numerical_failure: return msg::HQP_NOT_SOLVED;
    }
    return msg::HQP_NOT_SOLVED;
  }

  /// Message -> solver problem. Level matrices are resized only when a level's shape
  /// changes (contacts added or removed), so a steady problem costs no allocation.
  bool load(const msg::HqpProblem& in, msg::HqpSolution& out) {
    const auto n = static_cast<int>(in.num_variables());
    const std::size_t rows = in.lower().size();
    char why[200];
    auto reject = [&out, &why]() {
      out.message(why);
      return false;
    };
    if (n <= 0 || n > max_variables_)
      return std::snprintf(why, sizeof why, "num_variables %d outside [1, %lld]", n,
                           static_cast<long long>(max_variables_)), reject();
    if (in.upper().size() != rows || in.equality().size() != rows ||
        in.a().size() != rows * static_cast<std::size_t>(n))
      return std::snprintf(why, sizeof why, "sizes disagree: %zu rows of bounds, %zu upper, "
                           "%zu equality flags, %zu matrix entries for %d variables", rows,
                           in.upper().size(), in.equality().size(), in.a().size(), n), reject();
    const std::size_t cols = static_cast<std::size_t>(n);
    if (in.y0().size() != in.output_size() || in.y_matrix().size() != in.output_size() * cols ||
        in.y0_2().size() != in.output2_size() || in.y_matrix_2().size() != in.output2_size() * cols)
      return std::snprintf(why, sizeof why, "output maps: y0 %zu and y_matrix %zu values for %u "
                           "outputs, y0_2 %zu and y_matrix_2 %zu for %u, of %d variables",
                           in.y0().size(), in.y_matrix().size(), in.output_size(), in.y0_2().size(),
                           in.y_matrix_2().size(), in.output2_size(), n), reject();
    problem_.num_variables = n;
    problem_.levels.resize(in.levels().size());
    for (std::size_t k = 0; k < in.levels().size(); ++k) {
      const msg::HqpLevel& level = in.levels()[k];
      if (level.first_row() + level.row_count() > rows)
        return std::snprintf(why, sizeof why, "level %zu (%s) rows [%u, %u) beyond the %zu rows",
                             k, level.name().c_str(), level.first_row(),
                             level.first_row() + level.row_count(), rows), reject();
      hqp::HqpLevel& target = problem_.levels[k];
      const auto m = static_cast<int>(level.row_count());
      if (target.A.rows() != m || target.A.cols() != n) {
        target.A.resize(m, n);
        target.lower.resize(m);
        target.upper.resize(m);
      }
      for (int i = 0; i < m; ++i) {
        const std::size_t row = level.first_row() + static_cast<std::size_t>(i);
        for (int j = 0; j < n; ++j) target.A(i, j) = in.a()[row * static_cast<std::size_t>(n) + j];
        target.lower[i] = in.lower()[row];
        target.upper[i] = in.equality()[row] ? in.lower()[row] : in.upper()[row];
      }
      target.damping = level.damping();
      if (target.name != level.name().c_str()) target.name = level.name().to_string();
    }
    const std::string problem_error = hqp::validate(problem_);
    if (!problem_error.empty()) {
      std::snprintf(why, sizeof why, "%s", problem_error.c_str());
      return reject();
    }
    return true;
  }

  /// y = y0 + Y x for each output map present.
  void publish_command(const msg::HqpProblem& in) {
    const bool effort = in.output_kind() == msg::OUTPUT_JOINT_EFFORT && in.output_size() > 0;
    const bool acceleration = in.output2_size() > 0 || in.output_kind() ==
                                                           msg::OUTPUT_JOINT_ACCELERATION;
    if (!effort && !acceleration) return;
    msg::JointCommand& command = command_out_.sample();
    command.mode(msg::COMMAND_EFFORT);
    command.position().clear();
    command.velocity().clear();
    command.effort().clear();
    command.acceleration().clear();
    const auto n = static_cast<std::size_t>(in.num_variables());
    auto apply = [&](std::uint32_t size, const auto& y0, const auto& Y, std::vector<double>& y) {
      y.resize(size);
      for (std::size_t i = 0; i < size; ++i) {
        double value = y0[i];
        for (std::size_t j = 0; j < n; ++j) value += Y[i * n + j] * solution_.x[static_cast<int>(j)];
        y[i] = value;
      }
    };
    if (in.output_kind() == msg::OUTPUT_JOINT_EFFORT)
      apply(in.output_size(), in.y0(), in.y_matrix(), command.effort());
    else if (in.output_kind() == msg::OUTPUT_JOINT_ACCELERATION)
      apply(in.output_size(), in.y0(), in.y_matrix(), command.acceleration());
    if (in.output2_size() > 0) apply(in.output2_size(), in.y0_2(), in.y_matrix_2(), command.acceleration());
    command_out_.publish();
  }

  InputPort<msg::HqpProblem> problem_in_;
  OutputPort<msg::HqpSolution> solution_out_;
  OutputPort<msg::JointCommand> command_out_;
  std::int64_t max_variables_ = 160, max_rows_ = 320;
  bool warm_start_ = true;
  Solver solver_;
  hqp::HqpProblem problem_;
  hqp::HqpSolution solution_;
  bool have_previous_ = false;
};

}  // namespace foothold::components
