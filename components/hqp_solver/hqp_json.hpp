// HQP problems and solutions as JSON, for `foothold hqp solve FILE.json`: debugging a stack
// offline and comparing with other solvers.
//
// Problem file:
//   {
//     "num_variables": 3,
//     "solver": "cascade",                    // optional
//     "levels": [
//       { "name": "dynamics",                  // optional
//         "A": [[1, 0, 0], [0, 1, 1]],         // m rows of num_variables numbers
//         "lower": [0, -1], "upper": [0, "inf"], // numbers, "inf", "-inf" (or null: infinite)
//         "damping": 0 },                      // optional
//       ...
//     ]
//   }
// A row with lower == upper is an equality. Solution (printed): status, iterations, x, and
// per level: name, violation_norm, violation, active_set ("inactive", "lower", "upper",
// "equality"), multipliers (null where undefined).
#pragma once

#include <string>

#include "foothold/hqp/problem.hpp"
#include "foothold/hqp/solution.hpp"

namespace foothold::hqp {

/// Parses a problem; throws std::runtime_error naming the file, line/column or the level
/// and row that is wrong. `solver` receives the optional "solver" field ("" if absent).
HqpProblem problem_from_json(const std::string& text, const std::string& file_name,
                             std::string* solver = nullptr);

/// The solution as pretty-printed JSON.
std::string solution_to_json(const HqpProblem& problem, const HqpSolution& solution);

}  // namespace foothold::hqp
