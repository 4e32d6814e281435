#include "foothold/component.hpp"
#include "foothold/parameters.hpp"

#include <cstdio>
#include <sstream>
#include <stdexcept>

namespace foothold {

const char* to_string(LifecycleState state) {
  switch (state) {
    case LifecycleState::unconfigured: return "unconfigured";
    case LifecycleState::inactive: return "inactive";
    case LifecycleState::active: return "active";
    case LifecycleState::error: return "error";
    case LifecycleState::finalized: return "finalized";
  }
  return "?";
}

std::string ConfigureContext::resolve_path(const std::string& path) const {
  if (path.empty() || path.front() == '/' || root_directory.empty()) return path;
  return root_directory + "/" + path;
}

void Component::report(const char* format, ...) noexcept {
  va_list args;
  va_start(args, format);
  std::vsnprintf(message_, sizeof(message_), format, args);
  va_end(args);
}

void Declarations::add_port(PortDeclaration declaration) {
  for (const auto& port : ports_)
    if (port.name == declaration.name)
      throw std::logic_error("port '" + declaration.name + "' is declared twice");
  if (declaration.options.delay < 0 || declaration.options.delay > 1)
    throw std::logic_error("port '" + declaration.name + "': delay must be 0 or 1");
  ports_.push_back(std::move(declaration));
}

void Declarations::add_parameter(ParameterSpec spec) {
  if (find_parameter(spec.name))
    throw std::logic_error("parameter '" + spec.name + "' is declared twice");
  parameters_.push_back(std::move(spec));
}

const ParameterSpec* Declarations::find_parameter(const std::string& name) const {
  for (const auto& spec : parameters_)
    if (spec.name == name) return &spec;
  return nullptr;
}

void Declarations::parameter(const std::string& name, double& value, double default_value,
                             const std::string& description, Range range) {
  value = default_value;
  add_parameter({name, ParameterType::real, description, real_text(default_value), range, {}, 0,
                 &value});
}

void Declarations::parameter(const std::string& name, std::int64_t& value,
                             std::int64_t default_value, const std::string& description,
                             Range range) {
  value = default_value;
  add_parameter({name, ParameterType::integer, description, std::to_string(default_value), range, {},
                 0, &value});
}

void Declarations::parameter(const std::string& name, bool& value, bool default_value,
                             const std::string& description) {
  value = default_value;
  add_parameter({name, ParameterType::boolean, description, default_value ? "true" : "false",
                 {}, {}, 0, &value});
}

void Declarations::parameter(const std::string& name, std::string& value,
                             const std::string& default_value, const std::string& description,
                             std::vector<std::string> choices) {
  value = default_value;
  add_parameter({name, ParameterType::text, description, default_value, {}, std::move(choices),
                 0, &value});
}

void Declarations::parameter(const std::string& name, std::vector<double>& value,
                             const std::vector<double>& default_value,
                             const std::string& description, Range range,
                             std::size_t list_size) {
  value = default_value;
  std::string text;
  for (std::size_t i = 0; i < default_value.size(); ++i)
    text += (i ? " " : "") + real_text(default_value[i]);
  add_parameter({name, ParameterType::real_list, description, text, range, {}, list_size,
                 &value});
}

}  // namespace foothold
