#include "hqp_json.hpp"

#include <cmath>
#include <limits>
#include <stdexcept>

#include <nlohmann/json.hpp>

namespace foothold::hqp {
namespace {

using nlohmann::json;

[[noreturn]] void fail(const std::string& file, const std::string& where, const std::string& what) {
  throw std::runtime_error(file + ": " + where + ": " + what);
}

double bound(const json& value, double infinite, const std::string& file,
             const std::string& where) {
  constexpr double inf = std::numeric_limits<double>::infinity();
  if (value.is_null()) return infinite;
  if (value.is_number()) return value.get<double>();
  if (value.is_string()) {
    const auto text = value.get<std::string>();
    if (text == "inf" || text == "+inf") return inf;
    if (text == "-inf") return -inf;
  }
  fail(file, where, "expected a number, \"inf\", \"-inf\" or null, got " + value.dump());
}

const char* status_name(RowStatus status) {
  switch (status) {
    case RowStatus::inactive: return "inactive";
    case RowStatus::active_lower: return "lower";
    case RowStatus::active_upper: return "upper";
    case RowStatus::equality: return "equality";
  }
  return "?";
}

const char* status_name(HqpStatus status) {
  switch (status) {
    case HqpStatus::optimal: return "optimal";
    case HqpStatus::iteration_limit: return "iteration_limit";
    case HqpStatus::invalid_input: return "invalid_input";
    case HqpStatus::numerical_failure: return "numerical_failure";
  }
  return "?";
}

json number_or_null(double value) { return std::isfinite(value) ? json(value) : json(nullptr); }

}  // namespace

namespace {
HqpProblem parse_problem(const std::string& text, const std::string& file, std::string* solver);
}  // namespace

HqpProblem problem_from_json(const std::string& text, const std::string& file,
                             std::string* solver) {
  // nlohmann's own errors that pass the checks (a number too large for a double: "1e999")
  // still name the file.
  try {
    return parse_problem(text, file, solver);
  } catch (const json::exception& error) {
    throw std::runtime_error(file + ": " + error.what());
  }
}

namespace {
HqpProblem parse_problem(const std::string& text, const std::string& file, std::string* solver) {
  json root;
  try {
    root = json::parse(text);
  } catch (const json::parse_error& error) {
    // Turn the byte offset into line:column.
    std::size_t line = 1, column = 1;
    for (std::size_t i = 0; i + 1 < error.byte && i < text.size(); ++i) {
      if (text[i] == '\n') {
        ++line;
        column = 1;
      } else {
        ++column;
      }
    }
    fail(file, "line " + std::to_string(line) + ", column " + std::to_string(column),
         "malformed JSON");
  }
  if (!root.is_object()) fail(file, "top level", "expected an object");
  for (const auto& [key, value] : root.items())
    if (key != "num_variables" && key != "levels" && key != "solver")
      fail(file, "top level", "unknown field '" + key + "'; expected num_variables, levels, solver");
  // Bounded before it sizes anything (and before it is narrowed to int): a typo such as
  // 99999999999 must be an error, not a 20 GB allocation.
  constexpr long kMaxVariables = 100000;
  if (!root.contains("num_variables") || !root["num_variables"].is_number_integer() ||
      root["num_variables"].get<long>() <= 0 || root["num_variables"].get<long>() > kMaxVariables)
    fail(file, "num_variables", "expected a positive integer, at most " + std::to_string(kMaxVariables));
  if (solver) *solver = root.value("solver", std::string());
  HqpProblem problem;
  problem.num_variables = root["num_variables"].get<int>();
  const int n = problem.num_variables;
  if (!root.contains("levels") || !root["levels"].is_array())
    fail(file, "levels", "expected an array of levels");
  int k = 0;
  for (const auto& entry : root["levels"]) {
    const std::string where = "level " + std::to_string(k);
    if (!entry.is_object()) fail(file, where, "expected an object");
    for (const auto& [key, value] : entry.items())
      if (key != "name" && key != "A" && key != "lower" && key != "upper" && key != "damping")
        fail(file, where, "unknown field '" + key + "'; expected name, A, lower, upper, damping");
    HqpLevel level;
    level.name = entry.value("name", std::string());
    level.damping = entry.value("damping", 0.0);
    const json& A = entry.contains("A") ? entry["A"] : json::array();
    if (!A.is_array()) fail(file, where, "'A' must be an array of rows");
    const auto m = static_cast<int>(A.size());
    level.A.resize(m, n);
    level.lower.resize(m);
    level.upper.resize(m);
    const json& lower = entry.contains("lower") ? entry["lower"] : json::array();
    const json& upper = entry.contains("upper") ? entry["upper"] : json::array();
    if (!lower.is_array() || !upper.is_array() || static_cast<int>(lower.size()) != m ||
        static_cast<int>(upper.size()) != m)
      fail(file, where, "'lower' and 'upper' need " + std::to_string(m) + " entries (one per row of A)");
    for (int i = 0; i < m; ++i) {
      const std::string row = where + " row " + std::to_string(i);
      if (!A[i].is_array() || static_cast<int>(A[i].size()) != n)
        fail(file, row, "expected " + std::to_string(n) + " numbers");
      for (int j = 0; j < n; ++j) {
        if (!A[i][j].is_number()) fail(file, row, "entry " + std::to_string(j) + " is not a number");
        level.A(i, j) = A[i][j].get<double>();
      }
      level.lower[i] = bound(lower[i], -std::numeric_limits<double>::infinity(), file, row);
      level.upper[i] = bound(upper[i], std::numeric_limits<double>::infinity(), file, row);
    }
    problem.levels.push_back(std::move(level));
    ++k;
  }
  return problem;
}
}  // namespace

std::string solution_to_json(const HqpProblem& problem, const HqpSolution& solution) {
  json out;
  out["status"] = status_name(solution.status);
  out["iterations"] = solution.iterations;
  if (!solution.message.empty()) out["message"] = solution.message;
  out["x"] = json::array();
  for (int i = 0; i < solution.x.size(); ++i) out["x"].push_back(solution.x[i]);
  out["levels"] = json::array();
  for (std::size_t k = 0; k < solution.levels.size(); ++k) {
    const HqpLevelSolution& level = solution.levels[k];
    json entry;
    entry["name"] = k < problem.levels.size() ? problem.levels[k].name : "";
    entry["violation_norm"] = level.violation_norm;
    entry["violation"] = json::array();
    for (int i = 0; i < level.violation.size(); ++i) entry["violation"].push_back(level.violation[i]);
    entry["active_set"] = json::array();
    for (auto status : level.active_set) entry["active_set"].push_back(status_name(status));
    entry["multipliers"] = json::array();
    for (int i = 0; i < level.multipliers.size(); ++i)
      entry["multipliers"].push_back(number_or_null(level.multipliers[i]));
    out["levels"].push_back(entry);
  }
  return out.dump(2) + "\n";
}

}  // namespace foothold::hqp
