#include "describe_command.hpp"

#include <cmath>
#include <cstdio>
#include <sstream>
#include <stdexcept>

#include "foothold/runtime/plugin_loader.hpp"

namespace foothold::tools {
namespace {

std::string number(double value) {
  if (std::isinf(value)) return value > 0 ? "inf" : "-inf";
  std::ostringstream out;
  out << value;
  return out.str();
}

/// "[min, max]", "one of a, b", or "" when nothing bounds it.
std::string bounds(const ParameterSpec& spec) {
  if (!spec.choices.empty()) {
    std::string text = "one of ";
    for (std::size_t i = 0; i < spec.choices.size(); ++i) text += (i ? ", " : "") + spec.choices[i];
    return text;
  }
  if (spec.type == ParameterType::boolean || spec.type == ParameterType::text) return "";
  if (std::isinf(spec.range.min) && std::isinf(spec.range.max)) return "";
  std::string text = "[" + number(spec.range.min) + ", " + number(spec.range.max) + "]";
  if (spec.type == ParameterType::real_list && spec.list_size) text += " x " + std::to_string(spec.list_size);
  return text;
}

std::string port_options(const PortDeclaration& port) {
  if (!port.is_input) return "";
  std::string text = "delay " + std::to_string(port.options.delay);
  text += port.options.synchronous ? ", synchronous" : ", asynchronous";
  return text;
}

/// Markdown cells must not hold a bare '|'.
std::string cell(std::string text) {
  for (std::size_t at = text.find('|'); at != std::string::npos; at = text.find('|', at + 2)) text.replace(at, 1, "\\|");
  return text;
}

void describe(runtime::PluginLoader& loader, const std::string& name, bool markdown) {
  runtime::ComponentHandle handle = loader.create(name);
  Declarations declarations;
  handle->declare(declarations);
  const auto& descriptor = handle.library()->descriptor();
  if (markdown) {
    std::printf("Plugin `%s`: %s\n\n| port | direction | type | options |\n|---|---|---|---|\n", descriptor.name,
                descriptor.description);
    for (const auto& port : declarations.ports())
      std::printf("| `%s` | %s | `%s` | %s |\n", port.name.c_str(), port.is_input ? "in" : "out",
                  port.type_name.c_str(), port_options(port).c_str());
    std::printf("\n| parameter | type | default | range | meaning |\n|---|---|---|---|---|\n");
    for (const auto& spec : declarations.parameters())
      std::printf("| `%s` | %s | %s | %s | %s |\n", spec.name.c_str(), to_string(spec.type),
                  spec.default_text.empty() ? "(empty)" : ("`" + cell(spec.default_text) + "`").c_str(),
                  cell(bounds(spec)).c_str(), cell(spec.description).c_str());
    return;
  }
  std::printf("%s: %s\n  library %s\n", descriptor.name, descriptor.description, handle.library()->path().c_str());
  for (const auto& port : declarations.ports())
    std::printf("  %-6s %-24s %-34s %s\n", port.is_input ? "in" : "out", port.name.c_str(),
                port.type_name.c_str(), port_options(port).c_str());
  for (const auto& spec : declarations.parameters()) {
    const std::string range = bounds(spec);
    std::printf("  param  %-24s %-9s default '%s'%s\n         %s\n", spec.name.c_str(), to_string(spec.type),
                spec.default_text.c_str(), range.empty() ? "" : ("  " + range).c_str(), spec.description.c_str());
  }
}

}  // namespace

int command_describe(const std::vector<std::string>& words) {
  bool markdown = false;
  std::vector<std::string> plugins;
  for (const auto& word : words) {
    if (word == "--markdown") markdown = true;
    else if (!word.empty() && word[0] == '-') throw std::invalid_argument("describe: unknown option " + word);
    else plugins.push_back(word);
  }
  runtime::PluginLoader loader;
  if (plugins.empty()) {
    std::string folders;
    for (const auto& dir : loader.search_path()) folders += (folders.empty() ? "" : ", ") + dir;
    std::printf("plugins found in [%s]:\n", folders.c_str());
    for (const auto& name : loader.available()) {
      try {
        std::printf("  %-26s %s\n", name.c_str(), loader.load(name)->descriptor().description);
      } catch (const std::exception& error) {
        std::printf("  %-26s (cannot be loaded: %s)\n", name.c_str(), error.what());
      }
    }
    return 0;
  }
  for (std::size_t i = 0; i < plugins.size(); ++i) {
    if (i) std::printf("\n");
    describe(loader, plugins[i], markdown);
  }
  return 0;
}

}  // namespace foothold::tools
