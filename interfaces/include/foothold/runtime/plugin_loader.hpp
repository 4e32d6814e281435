// Loads component plugins with dlopen and creates component instances from them.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "foothold/plugin.hpp"

namespace foothold::runtime {

/// A loaded plugin library. Shared by every instance created from it; the library is
/// unloaded (dlclose) when the last instance and the last handle are gone.
class PluginLibrary {
 public:
  ~PluginLibrary();
  const std::string& path() const { return path_; }
  const foothold_plugin_descriptor& descriptor() const { return *descriptor_; }

 private:
  friend class PluginLoader;
  std::string path_;
  void* handle_ = nullptr;
  const foothold_plugin_descriptor* descriptor_ = nullptr;
  long long file_identity_ = 0;   // inode ^ mtime when loaded: detects a rebuilt library
};

/// A component instance together with the library its code lives in: destroyed through the
/// plugin's own `destroy`, before the library may be unloaded.
class ComponentHandle {
 public:
  ComponentHandle() = default;
  ComponentHandle(std::shared_ptr<PluginLibrary> library, Component* component);
  /// An instance built in code (no plugin library): deleted normally.
  static ComponentHandle owned(std::unique_ptr<Component> component);
  ComponentHandle(ComponentHandle&&) noexcept;
  ComponentHandle& operator=(ComponentHandle&&) noexcept;
  ~ComponentHandle();

  Component* get() const { return component_; }
  Component* operator->() const { return component_; }
  const std::shared_ptr<PluginLibrary>& library() const { return library_; }
  explicit operator bool() const { return component_ != nullptr; }

 private:
  void reset();
  std::shared_ptr<PluginLibrary> library_;
  Component* component_ = nullptr;
};

class PluginLoader {
 public:
  /// Folders searched for `libfoothold_<name>.so`, in order: $FOOTHOLD_PLUGIN_PATH
  /// (colon-separated), then `extra_dirs`, then the folder the runtime was built into.
  explicit PluginLoader(std::vector<std::string> extra_dirs = {});

  /// The library of plugin `name_or_path` (a plugin name, or a path to a .so). Throws
  /// std::runtime_error naming the library: not found (with the folders searched), dlopen
  /// failure, missing symbol, ABI mismatch (both versions), bad descriptor.
  std::shared_ptr<PluginLibrary> load(const std::string& name_or_path);
  /// The plugin names found in the search folders (first folder first, each name once).
  std::vector<std::string> available() const;

  /// A new instance of the plugin; throws as `load`, or if `create` fails.
  ComponentHandle create(const std::string& name_or_path);

  const std::vector<std::string>& search_path() const { return search_path_; }

 private:
  std::string locate(const std::string& name_or_path) const;
  std::vector<std::string> search_path_;
  std::vector<std::weak_ptr<PluginLibrary>> loaded_;
};

}  // namespace foothold::runtime
