#include "foothold/parameters.hpp"

#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdlib>
#include <sstream>
#include <stdexcept>

namespace foothold {

const char* to_string(ParameterType type) {
  switch (type) {
    case ParameterType::real: return "real";
    case ParameterType::integer: return "integer";
    case ParameterType::boolean: return "boolean";
    case ParameterType::text: return "text";
    case ParameterType::real_list: return "real list";
  }
  return "?";
}

namespace {

[[noreturn]] void reject(const ParameterSpec& spec, const std::string& text,
                         const std::string& expected) {
  throw std::invalid_argument("parameter '" + spec.name + "': value '" + text +
                              "' is not valid; expected " + expected);
}

std::string range_text(const Range& range) {
  std::ostringstream out;
  out << "in [" << range.min << ", " << range.max << "]";
  return out.str();
}

double parse_real(const ParameterSpec& spec, const std::string& text, const std::string& item) {
  const char* begin = item.c_str();
  char* end = nullptr;
  errno = 0;
  const double value = std::strtod(begin, &end);
  while (end && *end == ' ') ++end;
  if (item.empty() || end == begin || *end != '\0' || errno == ERANGE || !std::isfinite(value))
    reject(spec, text, std::string("a finite ") + to_string(spec.type));
  if (value < spec.range.min || value > spec.range.max)
    reject(spec, text, "a value " + range_text(spec.range));
  return value;
}

}  // namespace

void assign_parameter(const ParameterSpec& spec, const std::string& text) {
  switch (spec.type) {
    case ParameterType::real:
      *std::get<double*>(spec.target) = parse_real(spec, text, text);
      return;
    case ParameterType::integer: {
      char* end = nullptr;
      errno = 0;
      const long long value = std::strtoll(text.c_str(), &end, 10);
      if (text.empty() || *end != '\0' || errno == ERANGE) reject(spec, text, "an integer");
      if (static_cast<double>(value) < spec.range.min ||
          static_cast<double>(value) > spec.range.max)
        reject(spec, text, "an integer " + range_text(spec.range));
      *std::get<std::int64_t*>(spec.target) = value;
      return;
    }
    case ParameterType::boolean:
      if (text == "true" || text == "1") {
        *std::get<bool*>(spec.target) = true;
      } else if (text == "false" || text == "0") {
        *std::get<bool*>(spec.target) = false;
      } else {
        reject(spec, text, "true or false");
      }
      return;
    case ParameterType::text: {
      if (!spec.choices.empty()) {
        bool found = false;
        std::string list;
        for (const auto& choice : spec.choices) {
          found = found || choice == text;
          list += (list.empty() ? "" : ", ") + choice;
        }
        if (!found) reject(spec, text, "one of: " + list);
      }
      *std::get<std::string*>(spec.target) = text;
      return;
    }
    case ParameterType::real_list: {
      std::vector<double> values;
      std::string item;
      std::istringstream in(text);
      while (in >> item) {
        // Accept "1, 2, 3" as well as "1 2 3".
        if (!item.empty() && item.back() == ',') item.pop_back();
        if (!item.empty()) values.push_back(parse_real(spec, text, item));
      }
      if (spec.list_size != 0 && values.size() != spec.list_size)
        reject(spec, text, std::to_string(spec.list_size) + " numbers");
      *std::get<std::vector<double>*>(spec.target) = std::move(values);
      return;
    }
  }
}

std::string real_text(double value) {
  char text[32];
  const auto end = std::to_chars(text, text + sizeof text, value).ptr;   // shortest round trip
  return std::string(text, end);
}

std::string parameter_text(const ParameterSpec& spec) {
  std::ostringstream out;
  switch (spec.type) {
    case ParameterType::real: out << real_text(*std::get<double*>(spec.target)); break;
    case ParameterType::integer: out << *std::get<std::int64_t*>(spec.target); break;
    case ParameterType::boolean: out << (*std::get<bool*>(spec.target) ? "true" : "false"); break;
    case ParameterType::text: out << *std::get<std::string*>(spec.target); break;
    case ParameterType::real_list: {
      const auto& values = *std::get<std::vector<double>*>(spec.target);
      for (std::size_t i = 0; i < values.size(); ++i) out << (i ? " " : "") << real_text(values[i]);
      break;
    }
  }
  return out.str();
}

}  // namespace foothold
