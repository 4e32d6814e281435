#include "foothold/runtime/deployment.hpp"

#include <tinyxml2.h>

#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <utility>
#include <sstream>

namespace foothold::runtime {
namespace {

using tinyxml2::XMLElement;

class Parser {
 public:
  Parser(std::string file, const DeploymentOverrides& overrides)
      : file_(std::move(file)), overrides_(overrides) {}

  [[noreturn]] void fail(int line, const std::string& message) const {
    throw DeploymentError(file_, line, message);
  }

  void only_attributes(const XMLElement& element, std::set<std::string> allowed) const {
    for (auto* a = element.FirstAttribute(); a; a = a->Next()) {
      if (!allowed.count(a->Name())) {
        std::string list;
        for (const auto& name : allowed) list += (list.empty() ? "" : ", ") + name;
        fail(element.GetLineNum(), "unknown attribute '" + std::string(a->Name()) + "' on <" +
                                       element.Name() + ">; expected one of: " + list);
      }
    }
  }

  std::string required(const XMLElement& element, const char* attribute) const {
    const char* value = element.Attribute(attribute);
    if (!value || !*value)
      fail(element.GetLineNum(), "<" + std::string(element.Name()) + "> needs attribute '" +
                                     attribute + "'");
    return value;
  }

  std::string optional(const XMLElement& element, const char* attribute,
                       const std::string& fallback) const {
    const char* value = element.Attribute(attribute);
    return value ? value : fallback;
  }

  double positive_real(const XMLElement& element, const char* attribute, double fallback,
                       bool allow_zero) const {
    const char* value = element.Attribute(attribute);
    if (!value) return fallback;
    char* end = nullptr;
    errno = 0;
    const double number = std::strtod(value, &end);
    if (end == value || *end != '\0' || errno == ERANGE || !std::isfinite(number) ||
        number < 0.0 || (!allow_zero && number == 0.0))
      fail(element.GetLineNum(), "attribute '" + std::string(attribute) + "' = '" + value +
                                     "': expected a " +
                                     (allow_zero ? "non-negative" : "positive") +
                                     " number of seconds");
    return number;
  }

  long integer(const XMLElement& element, const char* attribute, long fallback, long min,
               long max) const {
    const char* value = element.Attribute(attribute);
    if (!value) return fallback;
    char* end = nullptr;
    errno = 0;
    const long number = std::strtol(value, &end, 10);
    if (end == value || *end != '\0' || errno == ERANGE || number < min || number > max)
      fail(element.GetLineNum(), "attribute '" + std::string(attribute) + "' = '" + value +
                                     "': expected an integer in [" + std::to_string(min) +
                                     ", " + std::to_string(max) + "]");
    return number;
  }

  void check_name(const XMLElement& element, const std::string& name, const char* what) const {
    for (char c : name)
      if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-'))
        fail(element.GetLineNum(), std::string(what) + " name '" + name +
                                       "': use letters, digits, '_' and '-' only");
  }

  void check_topic(const XMLElement& element, const std::string& topic) const {
    if (topic.empty() || topic.front() == '/' || topic.back() == '/')
      fail(element.GetLineNum(), "topic '" + topic + "': expected a non-empty name without "
                                 "leading or trailing '/'");
    for (char c : topic)
      if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '/'))
        fail(element.GetLineNum(), "topic '" + topic + "': use letters, digits, '_' and '/'");
    if (topic.rfind("foothold/", 0) == 0)
      fail(element.GetLineNum(), "topic '" + topic + "': the prefix foothold/ is reserved for "
                                 "the executors' own topics");
  }

  ComponentConfig component(const XMLElement& element, double base_period) const {
    only_attributes(element, {"name", "plugin", "divisor", "period"});
    ComponentConfig config;
    config.line = element.GetLineNum();
    config.name = required(element, "name");
    check_name(element, config.name, "component");
    config.plugin = substitute(required(element, "plugin"), config.line);
    config.divisor = static_cast<int>(integer(element, "divisor", 1, 1, 1000000));
    if (element.Attribute("period")) {
      if (element.Attribute("divisor"))
        fail(config.line, "component '" + config.name + "': give 'period' or 'divisor', not both");
      const double period = positive_real(element, "period", base_period, false);
      const double ratio = period / base_period;
      if (std::fabs(ratio - std::round(ratio)) > 1e-9 * ratio || std::round(ratio) < 1)
        fail(config.line, "component '" + config.name + "': period " + element.Attribute("period") +
                              " is not a whole multiple of the deployment period");
      config.divisor = static_cast<int>(std::round(ratio));
    }
    for (auto* child = element.FirstChildElement(); child; child = child->NextSiblingElement()) {
      const std::string tag = child->Name();
      if (tag == "param") {
        only_attributes(*child, {"name", "value"});
        const std::string name = required(*child, "name");
        if (!child->Attribute("value"))
          fail(child->GetLineNum(), "<param name=\"" + name + "\"> needs attribute 'value'");
        if (config.parameters.count(name))
          fail(child->GetLineNum(), "parameter '" + name + "' of component '" + config.name +
                                        "' is given twice");
        config.parameters[name] = {substitute(child->Attribute("value"), child->GetLineNum()),
                                   child->GetLineNum()};
      } else if (tag == "remap") {
        only_attributes(*child, {"port", "topic"});
        const std::string port = required(*child, "port");
        const std::string topic = required(*child, "topic");
        check_topic(*child, topic);
        if (config.remaps.count(port))
          fail(child->GetLineNum(), "port '" + port + "' of component '" + config.name +
                                        "' is remapped twice");
        config.remaps[port] = topic;
      } else {
        fail(child->GetLineNum(), "unknown element <" + tag + "> in <component>; expected "
                                  "<param> or <remap>");
      }
    }
    return config;
  }

  Deployment deployment(const XMLElement& root, const std::string& root_directory) {
    if (std::string(root.Name()) != "deployment")
      fail(root.GetLineNum(), "the root element is <" + std::string(root.Name()) +
                                  ">; expected <deployment>");
    only_attributes(root, {"name", "period", "mode", "duration", "domain", "transport",
                           "lockstep_timeout", "lockstep_link", "lockstep_spin", "root", "statistics", "accept_requests", "xmlns:xsi",
                           "xsi:noNamespaceSchemaLocation"});
    Deployment d;
    d.file = file_;
    d.name = required(root, "name");
    check_name(root, d.name, "deployment");
    d.period = positive_real(root, "period", 0.001, false);
    const std::string mode = overrides_.mode.empty() ? optional(root, "mode", "lockstep") : overrides_.mode;
    if (mode == "lockstep") d.mode = RunMode::lockstep;
    else if (mode == "realtime") d.mode = RunMode::realtime;
    else fail(root.GetLineNum(), "mode '" + mode + "': expected lockstep or realtime");
    d.duration = positive_real(root, "duration", 0.0, true);
    d.domain = static_cast<int>(integer(root, "domain", 0, 0, 232));
    try {
      d.transport = parse_transport(overrides_.transport.empty()
                                        ? optional(root, "transport", "localhost")
                                        : overrides_.transport);
    } catch (const std::invalid_argument& error) {
      fail(root.GetLineNum(), error.what());
    }
    d.lockstep_timeout = positive_real(root, "lockstep_timeout", 10.0, false);
    const std::string link = overrides_.lockstep_link.empty()
                                 ? optional(root, "lockstep_link", "shared_memory")
                                 : overrides_.lockstep_link;
    if (link == "shared_memory") d.lockstep_link = LockstepLink::shared_memory;
    else if (link == "dds") d.lockstep_link = LockstepLink::dds;
    else fail(root.GetLineNum(), "lockstep_link '" + link + "': expected shared_memory or dds");
    d.lockstep_spin = positive_real(root, "lockstep_spin", Deployment::kDefaultLockstepSpin, true);
    const std::string statistics = optional(root, "statistics", "false");
    if (statistics != "true" && statistics != "false")
      fail(root.GetLineNum(), "statistics '" + statistics + "': expected true or false");
    d.statistics = statistics == "true";
    const std::string accept = optional(root, "accept_requests", "true");
    if (accept != "true" && accept != "false")
      fail(root.GetLineNum(), "accept_requests '" + accept + "': expected true or false");
    d.accept_requests = accept == "true";
    const std::string relative_root = optional(root, "root", ".");
    d.root_directory = std::filesystem::weakly_canonical(
        std::filesystem::path(root_directory) / relative_root).string();

    read_args(root);
    std::set<std::string> component_names;
    for (auto* child = root.FirstChildElement(); child; child = child->NextSiblingElement()) {
      if (std::string(child->Name()) == "arg") continue;   // read_args
      if (std::string(child->Name()) == "record") {
        record_policy(*child, d.record);
        continue;
      }
      if (std::string(child->Name()) == "security") {
        // <security dir="DIR" create="false"/>: DDS Security for every participant.
        only_attributes(*child, {"dir", "create"});
        d.security.dir = required(*child, "dir");
        if (d.security.dir.empty()) fail(child->GetLineNum(), "<security dir> is empty");
        const std::string create = optional(*child, "create", "false");
        if (create != "true" && create != "false")
          fail(child->GetLineNum(), "<security create> '" + create + "': expected true or false");
        d.security.create_missing = create == "true";
        d.security.line = child->GetLineNum();
        continue;
      }
      if (std::string(child->Name()) != "process")
        fail(child->GetLineNum(), "unknown element <" + std::string(child->Name()) +
                                      "> in <deployment>; expected <arg>, <record>, <security> or <process>");
      only_attributes(*child, {"name", "priority", "cpu"});
      ProcessConfig process;
      process.line = child->GetLineNum();
      process.name = required(*child, "name");
      check_name(*child, process.name, "process");
      if (d.find_process(process.name))
        fail(process.line, "process '" + process.name + "' is defined twice");
      process.priority = static_cast<int>(integer(*child, "priority", 0, 0, 99));
      process.cpu = static_cast<int>(integer(*child, "cpu", -1, -1, 1023));
      for (auto* c = child->FirstChildElement(); c; c = c->NextSiblingElement()) {
        if (std::string(c->Name()) != "component")
          fail(c->GetLineNum(), "unknown element <" + std::string(c->Name()) +
                                    "> in <process>; expected <component>");
        ComponentConfig config = component(*c, d.period);
        config.process = process.name;
        if (!component_names.insert(config.name).second)
          fail(config.line, "component '" + config.name + "' is defined twice");
        process.components.push_back(std::move(config));
      }
      if (process.components.empty())
        fail(process.line, "process '" + process.name + "' has no <component>");
      d.processes.push_back(std::move(process));
    }
    if (d.processes.empty())
      fail(root.GetLineNum(), "deployment '" + d.name + "' has no <process>");
    apply_isolation(d);
    apply_parameter_overrides(d);
    return d;
  }

  // <arg name="seed" value="1"/>: a value that parameters use as $(seed), which the command
  // line may override (--set seed=5).
  void read_args(const XMLElement& root) {
    for (auto* child = root.FirstChildElement("arg"); child; child = child->NextSiblingElement("arg")) {
      only_attributes(*child, {"name", "value"});
      const std::string name = required(*child, "name");
      check_name(*child, name, "arg");
      if (!child->Attribute("value")) fail(child->GetLineNum(), "<arg name=\"" + name + "\"> needs attribute 'value'");
      if (args_.count(name)) fail(child->GetLineNum(), "arg '" + name + "' is defined twice");
      args_[name] = child->Attribute("value");
    }
    for (const auto& [name, value] : overrides_.args) {
      if (!args_.count(name)) {
        std::string known;
        for (const auto& [n, v] : args_) known += (known.empty() ? "" : ", ") + n;
        fail(0, "--set " + name + "=" + value + ": the deployment has no <arg name=\"" + name +
                    "\"> (its args: " + (known.empty() ? "none" : known) +
                    "; a component parameter is COMPONENT.PARAMETER)");
      }
      args_[name] = value;
    }
  }

  // "$(name)" in a parameter value is the arg's value; "$$" is a '$'.
  std::string substitute(const std::string& text, int line) const {
    std::string out;
    for (std::size_t i = 0; i < text.size(); ++i) {
      if (text[i] != '$') {
        out += text[i];
      } else if (i + 1 < text.size() && text[i + 1] == '$') {
        out += '$';
        ++i;
      } else if (i + 1 < text.size() && text[i + 1] == '(') {
        const std::size_t end = text.find(')', i);
        if (end == std::string::npos) fail(line, "'" + text + "': $( without its )");
        const std::string name = text.substr(i + 2, end - i - 2);
        auto found = args_.find(name);
        if (found == args_.end()) fail(line, "'" + text + "': no <arg name=\"" + name + "\">");
        out += found->second;
        i = end;
      } else {
        fail(line, "'" + text + "': a '$' is $(ARG) or $$");
      }
    }
    return out;
  }

  // --isolate COMPONENT: the component leaves its <process> for one of its own, named after
  // it, with the same scheduling; the wiring is unchanged (its topics now cross processes).
  void apply_isolation(Deployment& d) const {
    for (const auto& name : overrides_.isolate) {
      ProcessConfig* from = nullptr;
      for (auto& process : d.processes)
        for (auto& c : process.components)
          if (c.name == name) from = &process;
      if (!from) fail(0, "--isolate " + name + ": no component '" + name + "'");
      if (from->components.size() == 1) continue;   // alone already
      if (d.find_process(name))
        fail(0, "--isolate " + name + ": a process is already named '" + name + "'");
      ProcessConfig own;
      own.name = name;
      own.priority = from->priority;
      own.cpu = from->cpu;
      own.line = from->line;
      for (auto c = from->components.begin(); c != from->components.end(); ++c)
        if (c->name == name) {
          own.components.push_back(*c);
          own.components.back().process = name;
          from->components.erase(c);
          break;
        }
      d.processes.push_back(std::move(own));
    }
  }

  // --set COMPONENT.PARAMETER=VALUE, after the file is read.
  void apply_parameter_overrides(Deployment& d) const {
    for (const auto& [key, value] : overrides_.parameters) {
      const auto dot = key.find('.');
      const std::string component = key.substr(0, dot), parameter = key.substr(dot + 1);
      ComponentConfig* config = d.find_component(component);
      if (!config) fail(0, "--set " + key + "=" + value + ": no component '" + component + "'");
      config->parameters[parameter] = {value, 0};
    }
  }

  // <record every="N"><topic name="T" every="M"/>...</record>: which ticks a recording keeps.
  void record_policy(const XMLElement& element, RecordPolicy& policy) const {
    only_attributes(element, {"every"});
    policy.every = static_cast<int>(integer(element, "every", 1, 1, 1000000000));
    for (auto* c = element.FirstChildElement(); c; c = c->NextSiblingElement()) {
      if (std::string(c->Name()) != "topic")
        fail(c->GetLineNum(), "unknown element <" + std::string(c->Name()) +
                                  "> in <record>; expected <topic>");
      only_attributes(*c, {"name", "every"});
      const std::string topic = required(*c, "name");
      check_topic(*c, topic);
      if (policy.topic_every.count(topic))
        fail(c->GetLineNum(), "topic '" + topic + "' is listed twice in <record>");
      policy.topic_every[topic] = static_cast<int>(integer(*c, "every", 1, 0, 1000000000));
    }
  }

 private:
  std::string file_;
  const DeploymentOverrides& overrides_;
  std::map<std::string, std::string> args_;
};

}  // namespace

const ComponentConfig* Deployment::find_component(const std::string& component) const {
  for (const auto& process : processes)
    for (const auto& c : process.components)
      if (c.name == component) return &c;
  return nullptr;
}

ComponentConfig* Deployment::find_component(const std::string& component) {
  return const_cast<ComponentConfig*>(std::as_const(*this).find_component(component));
}

const ProcessConfig* Deployment::find_process(const std::string& process) const {
  for (const auto& p : processes)
    if (p.name == process) return &p;
  return nullptr;
}

std::uint64_t Deployment::tick_count() const {
  if (duration <= 0.0) return 0;
  return static_cast<std::uint64_t>(std::llround(duration / period));
}

void DeploymentOverrides::add(const std::string& assignment) {
  const auto equals = assignment.find('=');
  if (equals == std::string::npos || equals == 0)
    throw std::invalid_argument("--set '" + assignment + "': expected NAME=VALUE (an <arg> of the "
                                "deployment, or COMPONENT.PARAMETER)");
  const std::string name = assignment.substr(0, equals), value = assignment.substr(equals + 1);
  const auto dot = name.find('.');
  if (dot == std::string::npos) {
    args[name] = value;
  } else {
    if (dot == 0 || dot + 1 == name.size() || name.find('.', dot + 1) != std::string::npos)
      throw std::invalid_argument("--set '" + assignment + "': expected COMPONENT.PARAMETER=VALUE");
    parameters[name] = value;
  }
}

Deployment parse_deployment(const std::string& xml, const std::string& file_name,
                            const std::string& root_directory, const DeploymentOverrides& overrides) {
  tinyxml2::XMLDocument document;
  if (document.Parse(xml.c_str(), xml.size()) != tinyxml2::XML_SUCCESS) {
    const char* detail = document.ErrorStr();
    throw DeploymentError(file_name, document.ErrorLineNum(),
                          std::string("malformed XML: ") + (detail ? detail : "parse error"));
  }
  const XMLElement* root = document.RootElement();
  if (!root) throw DeploymentError(file_name, 1, "empty document; expected <deployment>");
  return Parser(file_name, overrides).deployment(*root, root_directory);
}

Deployment load_deployment(const std::string& path, const DeploymentOverrides& overrides) {
  std::ifstream in(path);
  if (!in) throw DeploymentError(path, 0, "cannot read the deployment file");
  std::stringstream text;
  text << in.rdbuf();
  const std::string directory =
      std::filesystem::absolute(std::filesystem::path(path)).parent_path().string();
  return parse_deployment(text.str(), path, directory, overrides);
}

}  // namespace foothold::runtime
