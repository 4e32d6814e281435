#include "foothold/runtime/recording.hpp"

#include <sys/stat.h>

#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <stdexcept>

#include <tinyxml2.h>

namespace foothold::runtime {

struct IdlFileText { const char* name; const char* text; };
extern const IdlFileText kIdlFiles[];
extern const std::size_t kIdlFileCount;

namespace {

std::string without_preprocessor_lines(const std::string& text) {
  std::istringstream in(text);
  std::string line, out;
  while (std::getline(in, line)) {
    const auto first = line.find_first_not_of(" \t");
    if (first != std::string::npos && line[first] == '#') continue;
    out += line;
    out += '\n';
  }
  return out;
}

bool defines(const std::string& idl, const std::string& short_name) {
  for (const char* keyword : {"struct ", "enum "}) {
    const std::string key = std::string(keyword) + short_name;
    for (auto at = idl.find(key); at != std::string::npos; at = idl.find(key, at + 1)) {
      const char next = at + key.size() < idl.size() ? idl[at + key.size()] : ' ';
      if (next == ' ' || next == '{' || next == '\n') return true;
    }
  }
  return false;
}

std::string read_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

bool is_regular_file(const std::string& path) {
  struct stat st {};
  return ::stat(path.c_str(), &st) == 0 && S_ISREG(st.st_mode);
}

std::string media_type_of(const std::string& path) {
  const auto dot = path.rfind('.');
  const std::string ext = dot == std::string::npos ? "" : path.substr(dot + 1);
  if (ext == "xml" || ext == "urdf" || ext == "xacro" || ext == "sdf") return "application/xml";
  if (ext == "json") return "application/json";
  if (ext == "stl") return "model/stl";
  if (ext == "dae") return "model/vnd.collada+xml";
  return "text/plain";
}

/// The mesh files a URDF names (`<mesh filename="...">`) that exist beside it, attached under
/// the name the URDF gives them (so a viewer finds them by that name). `package://PKG/rest`
/// is looked up as `rest` beside the URDF and one folder up.
template <class Attach>
void attach_meshes(const std::string& urdf_path, Attach&& attach) {
  const std::string text = read_file(urdf_path);
  if (text.find("<robot") == std::string::npos) return;
  const std::string dir = urdf_path.substr(0, urdf_path.rfind('/') + 1);
  const std::string key = "filename=\"";
  for (auto at = text.find(key); at != std::string::npos; at = text.find(key, at + 1)) {
    const auto start = at + key.size();
    const auto end = text.find('"', start);
    if (end == std::string::npos) break;
    const std::string name = text.substr(start, end - start);
    std::vector<std::string> candidates;
    if (name.rfind("package://", 0) == 0) {
      const auto slash = name.find('/', 10);
      if (slash == std::string::npos) continue;
      const std::string rest = name.substr(slash + 1);
      candidates = {dir + rest, dir + "../" + rest};
    } else if (name.rfind("file://", 0) == 0) {
      candidates = {name.substr(7)};
    } else {
      candidates = {name[0] == '/' ? name : dir + name};
    }
    for (const auto& candidate : candidates)
      if (is_regular_file(candidate)) {
        attach(name, candidate);
        break;
      }
  }
}

/// The URDF a robot description names (model/robot_description.hpp), "" for any other file.
std::string described_urdf(const std::string& path) {
  tinyxml2::XMLDocument document;
  if (document.LoadFile(path.c_str()) != tinyxml2::XML_SUCCESS) return "";
  const tinyxml2::XMLElement* root = document.RootElement();
  if (!root || std::string(root->Name()) != "robot_description" || !root->Attribute("urdf")) return "";
  return (std::filesystem::path(path).parent_path() / root->Attribute("urdf")).lexically_normal().string();
}

}  // namespace

std::string idl_schema_text(const std::string& type_name) {
  const auto colon = type_name.rfind("::");
  const std::string short_name = colon == std::string::npos ? type_name : type_name.substr(colon + 2);
  std::string common;
  for (std::size_t i = 0; i < kIdlFileCount; ++i)
    if (std::string(kIdlFiles[i].name) == "common.idl") common = without_preprocessor_lines(kIdlFiles[i].text);
  for (std::size_t i = 0; i < kIdlFileCount; ++i) {
    const std::string text = without_preprocessor_lines(kIdlFiles[i].text);
    if (!defines(text, short_name)) continue;
    return std::string(kIdlFiles[i].name) == "common.idl" ? text : common + text;
  }
  throw std::invalid_argument("no IDL file defines type " + type_name);
}

std::unique_ptr<Recorder> open_recording(const std::string& path, const Deployment& deployment,
                                         const std::string& process) {
  auto recorder = std::make_unique<Recorder>(path, Recorder::Options{});
  mcap::Writer& writer = recorder->writer();
  std::ostringstream period;
  period.precision(17);
  period << deployment.period;
  std::ostringstream duration;
  duration.precision(17);
  duration << deployment.duration;
  writer.add_metadata({kDeploymentMetadata,
                       {{"name", deployment.name},
                        {"file", deployment.file},
                        {"period", period.str()},
                        {"mode", deployment.mode == RunMode::lockstep ? "lockstep" : "realtime"},
                        {"duration", duration.str()},
                        {"process", process}}});
  // Files the deployment names: the deployment itself and any parameter that is a path to a
  // file under the deployment's root. Each file is attached once, under its deployment path.
  std::map<std::string, std::string> files;
  std::set<std::string> attached;
  auto attach = [&](const std::string& name, const std::string& file) {
    if (!attached.insert(name).second) return;
    writer.add_attachment({0, 0, name, media_type_of(file), read_file(file)});
  };
  if (!deployment.file.empty() && is_regular_file(deployment.file)) {
    attach("deployment.xml", deployment.file);
    files["deployment"] = "deployment.xml";
  }
  for (const auto& p : deployment.processes) {
    for (const auto& c : p.components) {
      for (const auto& [name, value] : c.parameters) {
        if (value.value.empty() || value.value.find('\n') != std::string::npos) continue;
        const std::string full = value.value[0] == '/' ? value.value
                                                       : deployment.root_directory + "/" + value.value;
        if (!is_regular_file(full)) continue;
        attach(value.value, full);
        files[c.name + "." + name] = value.value;
        attach_meshes(full, attach);
        // A robot description: its URDF too (and the URDF's meshes), which a viewer draws.
        const std::string urdf = described_urdf(full);
        if (!urdf.empty() && is_regular_file(urdf)) {
          const std::string relative =
              std::filesystem::path(urdf).lexically_relative(deployment.root_directory).lexically_normal().string();
          attach(relative, urdf);
          files[c.name + "." + name + ".urdf"] = relative;
          attach_meshes(urdf, attach);
        }
      }
    }
  }
  writer.add_metadata({kFilesMetadata, files});
  return recorder;
}

}  // namespace foothold::runtime
