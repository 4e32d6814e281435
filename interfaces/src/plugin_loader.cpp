#include "foothold/runtime/plugin_loader.hpp"

#include <dlfcn.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>

namespace foothold::runtime {
namespace {

long long file_identity(const std::string& path) {
  struct stat info {};
  if (::stat(path.c_str(), &info) != 0) return 0;
  return static_cast<long long>(info.st_ino) ^
         (static_cast<long long>(info.st_mtim.tv_sec) * 1000000000LL + info.st_mtim.tv_nsec);
}

bool is_file(const std::string& path) {
  struct stat info {};
  return ::stat(path.c_str(), &info) == 0 && S_ISREG(info.st_mode);
}

/// The folders of the shipped plugins, found from where this runtime library is, so that a
/// build tree and an installed tree (moved anywhere) both work: installed, PREFIX/lib/
/// foothold/plugins beside PREFIX/lib/libfoothold_runtime.so; in a build tree, the library's
/// own folder, where the plugins are built.
std::vector<std::string> shipped_plugin_dirs() {
  Dl_info info{};
  if (!dladdr(reinterpret_cast<void*>(&is_file), &info) || !info.dli_fname) return {};
  const std::filesystem::path library_dir = std::filesystem::path(info.dli_fname).parent_path();
  std::vector<std::string> dirs;
  for (const auto& dir : {library_dir / "foothold" / "plugins", library_dir}) {
    std::error_code error;
    if (std::filesystem::is_directory(dir, error)) dirs.push_back(dir.lexically_normal().string());
  }
  return dirs;
}

}  // namespace

PluginLibrary::~PluginLibrary() {
  if (handle_) ::dlclose(handle_);
}

ComponentHandle::ComponentHandle(std::shared_ptr<PluginLibrary> library, Component* component)
    : library_(std::move(library)), component_(component) {}

ComponentHandle ComponentHandle::owned(std::unique_ptr<Component> component) {
  return ComponentHandle(nullptr, component.release());
}

ComponentHandle::ComponentHandle(ComponentHandle&& other) noexcept
    : library_(std::move(other.library_)), component_(other.component_) {
  other.component_ = nullptr;
}

ComponentHandle& ComponentHandle::operator=(ComponentHandle&& other) noexcept {
  if (this != &other) {
    reset();
    library_ = std::move(other.library_);
    component_ = other.component_;
    other.component_ = nullptr;
  }
  return *this;
}

ComponentHandle::~ComponentHandle() { reset(); }

void ComponentHandle::reset() {
  if (component_) {
    if (library_) library_->descriptor().destroy(component_);
    else delete component_;
  }
  component_ = nullptr;
  library_.reset();  // may dlclose: after the instance is gone
}

PluginLoader::PluginLoader(std::vector<std::string> extra_dirs) {
  if (const char* env = std::getenv("FOOTHOLD_PLUGIN_PATH")) {
    std::stringstream in(env);
    std::string dir;
    while (std::getline(in, dir, ':'))
      if (!dir.empty()) search_path_.push_back(dir);
  }
  for (auto& dir : extra_dirs) search_path_.push_back(std::move(dir));
  for (auto& dir : shipped_plugin_dirs()) search_path_.push_back(std::move(dir));
}

std::vector<std::string> PluginLoader::available() const {
  std::vector<std::string> names;
  for (const auto& dir : search_path_) {
    std::error_code error;
    std::vector<std::string> here;
    for (const auto& entry : std::filesystem::directory_iterator(dir, error)) {
      const std::string file = entry.path().filename().string();
      const std::string prefix = "libfoothold_", suffix = ".so";
      if (file.size() <= prefix.size() + suffix.size() || file.rfind(prefix, 0) != 0 ||
          file.compare(file.size() - suffix.size(), suffix.size(), suffix) != 0)
        continue;
      const std::string name = file.substr(prefix.size(), file.size() - prefix.size() - suffix.size());
      if (name == "runtime" || name == "msgs") continue;   // the framework's own libraries, beside the plugins
      here.push_back(name);
    }
    std::sort(here.begin(), here.end());
    for (auto& name : here)
      if (std::find(names.begin(), names.end(), name) == names.end()) names.push_back(std::move(name));
  }
  return names;
}

std::string PluginLoader::locate(const std::string& name_or_path) const {
  if (name_or_path.find('/') != std::string::npos ||
      (name_or_path.size() > 3 && name_or_path.rfind(".so") == name_or_path.size() - 3)) {
    if (!is_file(name_or_path))
      throw std::runtime_error("plugin library '" + name_or_path + "' not found");
    return name_or_path;
  }
  const std::string file = "libfoothold_" + name_or_path + ".so";
  std::string searched;
  for (const auto& dir : search_path_) {
    const std::string candidate = dir + "/" + file;
    if (is_file(candidate)) return candidate;
    searched += (searched.empty() ? "" : ", ") + dir;
  }
  throw std::runtime_error("plugin '" + name_or_path + "': library " + file +
                           " not found in [" + searched +
                           "] (set FOOTHOLD_PLUGIN_PATH to add folders)");
}

std::shared_ptr<PluginLibrary> PluginLoader::load(const std::string& name_or_path) {
  const std::string path = std::filesystem::absolute(locate(name_or_path)).lexically_normal();
  const long long identity = file_identity(path);

  // The same, unchanged library is shared. A library rebuilt since it was loaded is loaded
  // again from a private copy, because dlopen would hand back the stale code under the same
  // path (the rclcpp container limitation: a rebuilt plugin cannot be hot-swapped).
  std::string open_path = path;
  bool stale_copy_loaded = false;
  for (auto it = loaded_.begin(); it != loaded_.end();) {
    auto library = it->lock();
    if (!library) {
      it = loaded_.erase(it);
      continue;
    }
    if (library->path_ == path) {
      if (library->file_identity_ == identity) return library;
      stale_copy_loaded = true;
    }
    ++it;
  }
  std::string private_copy;
  if (stale_copy_loaded) {
    char templ[] = "/tmp/foothold-plugin-XXXXXX";
    const int fd = ::mkstemp(templ);
    if (fd < 0) throw std::runtime_error("plugin library '" + path + "': cannot make a copy");
    ::close(fd);
    private_copy = std::string(templ) + ".so";
    std::filesystem::copy_file(path, private_copy,
                               std::filesystem::copy_options::overwrite_existing);
    std::filesystem::remove(templ);
    open_path = private_copy;
  }

  void* handle = ::dlopen(open_path.c_str(), RTLD_NOW | RTLD_LOCAL);
  if (!private_copy.empty()) std::filesystem::remove(private_copy);
  if (!handle) {
    const char* error = ::dlerror();
    throw std::runtime_error("plugin library '" + path + "': dlopen failed: " +
                             (error ? error : "unknown error"));
  }
  auto library = std::shared_ptr<PluginLibrary>(new PluginLibrary());
  library->path_ = path;
  library->handle_ = handle;
  library->file_identity_ = identity;

  ::dlerror();
  const auto* abi = static_cast<const std::uint32_t*>(::dlsym(handle, "foothold_plugin_abi_version"));
  if (!abi)
    throw std::runtime_error("plugin library '" + path +
                             "': symbol foothold_plugin_abi_version is missing (not a foothold "
                             "plugin? use FOOTHOLD_PLUGIN in its sources)");
  if (*abi != FOOTHOLD_PLUGIN_ABI_VERSION)
    throw std::runtime_error("plugin library '" + path + "': plugin ABI version " +
                             std::to_string(*abi) + ", this runtime needs version " +
                             std::to_string(FOOTHOLD_PLUGIN_ABI_VERSION) + "; rebuild it");
  using Entry = const foothold_plugin_descriptor* (*)();
  auto entry = reinterpret_cast<Entry>(::dlsym(handle, "foothold_plugin"));
  if (!entry)
    throw std::runtime_error("plugin library '" + path + "': symbol foothold_plugin is missing");
  const foothold_plugin_descriptor* descriptor = entry();
  if (!descriptor || !descriptor->name || !descriptor->create || !descriptor->destroy)
    throw std::runtime_error("plugin library '" + path + "': incomplete plugin descriptor");
  if (std::string(descriptor->compiler) != FOOTHOLD_PLUGIN_COMPILER)
    throw std::runtime_error("plugin library '" + path + "': built with " +
                             descriptor->compiler + ", this runtime with " +
                             FOOTHOLD_PLUGIN_COMPILER + "; rebuild it");
  library->descriptor_ = descriptor;
  loaded_.push_back(library);
  return library;
}

ComponentHandle PluginLoader::create(const std::string& name_or_path) {
  auto library = load(name_or_path);
  Component* component = nullptr;
  try {
    component = library->descriptor().create();
  } catch (const std::exception& error) {
    throw std::runtime_error("plugin library '" + library->path() +
                             "': creating the component failed: " + error.what());
  }
  if (!component)
    throw std::runtime_error("plugin library '" + library->path() + "': create returned null");
  return ComponentHandle(std::move(library), component);
}

}  // namespace foothold::runtime
