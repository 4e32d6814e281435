// The plugin ABI: a component library exports two C symbols.
//
//   uint32_t foothold_plugin_abi_version      == FOOTHOLD_PLUGIN_ABI_VERSION
//   const foothold_plugin_descriptor* foothold_plugin()
//
// The loader reads the version first and refuses a mismatch before it touches anything else,
// naming the library and both versions. Write `FOOTHOLD_PLUGIN(MyComponent, "my_name", "...")`
// once in the plugin's sources.
#pragma once

#include <cstdint>

#include "foothold/component.hpp"

/// Bump when Component, ports, Declarations or the descriptor change layout or meaning.
#define FOOTHOLD_PLUGIN_ABI_VERSION 1u

extern "C" {
struct foothold_plugin_descriptor {
  const char* name;            ///< plugin name, as used in deployments
  const char* description;     ///< one line
  const char* compiler;        ///< compiler that built it (C++ ABI: same std library needed)
  foothold::Component* (*create)();
  void (*destroy)(foothold::Component*);
};
}

#define FOOTHOLD_PLUGIN_STRINGIFY2(x) #x
#define FOOTHOLD_PLUGIN_STRINGIFY(x) FOOTHOLD_PLUGIN_STRINGIFY2(x)
#define FOOTHOLD_PLUGIN_COMPILER \
  "gcc " FOOTHOLD_PLUGIN_STRINGIFY(__GNUC__) "." FOOTHOLD_PLUGIN_STRINGIFY(__GNUC_MINOR__)

#define FOOTHOLD_PLUGIN(ComponentClass, plugin_name, plugin_description)                    \
  extern "C" __attribute__((visibility("default")))                                         \
  const std::uint32_t foothold_plugin_abi_version = FOOTHOLD_PLUGIN_ABI_VERSION;            \
  extern "C" __attribute__((visibility("default")))                                         \
  const foothold_plugin_descriptor* foothold_plugin() {                                     \
    static const foothold_plugin_descriptor descriptor{                                     \
        plugin_name, plugin_description, FOOTHOLD_PLUGIN_COMPILER,                          \
        []() -> foothold::Component* { return new ComponentClass(); },                      \
        [](foothold::Component* component) { delete component; }};                         \
    return &descriptor;                                                                     \
  }
