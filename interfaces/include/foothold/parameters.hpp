// Declared component parameters: type, default, bounds and documentation, checked at
// configure time (never in the loop). A parameter is bound to a member of the component;
// the executor parses the deployment's text value into it before `configure()`.
#pragma once

#include <cstdint>
#include <limits>
#include <string>
#include <variant>
#include <vector>

namespace foothold {

enum class ParameterType { real, integer, boolean, text, real_list };

const char* to_string(ParameterType type);

/// Inclusive bounds of a numeric parameter (each element of a real list).
struct Range {
  double min = -std::numeric_limits<double>::infinity();
  double max = std::numeric_limits<double>::infinity();
};

/// One declared parameter. `target` points into the component that declared it.
struct ParameterSpec {
  std::string name;
  ParameterType type = ParameterType::real;
  std::string description;
  std::string default_text;            // the default, as it would be written in a deployment
  Range range;                         // real, integer and real_list only
  std::vector<std::string> choices;    // text only; empty: any text
  std::size_t list_size = 0;           // real_list only; 0: any size
  std::variant<double*, std::int64_t*, bool*, std::string*, std::vector<double>*> target;
};

/// Parses `text` as the value of `spec` and stores it into the bound member. Throws
/// std::invalid_argument naming the parameter, the value and what was expected.
void assign_parameter(const ParameterSpec& spec, const std::string& text);

/// The current value of the bound member, as text (round-trips through assign_parameter).
std::string parameter_text(const ParameterSpec& spec);

/// The shortest text that reads back as exactly `value` (0.1, not 0.10000000000000001).
std::string real_text(double value);

}  // namespace foothold
