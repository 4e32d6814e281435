# foothold_add_plugin(NAME SOURCES... [LIBRARIES ...])
#
# Builds the component plugin `libfoothold_<NAME>.so` in the plugin folder: a shared library
# that exports the C factory of interfaces/include/foothold/plugin.hpp. The runtime and the
# message types are linked, never copied into the plugin, so unloading a plugin cannot take a
# registered DDS type support with it.
#
# The same function serves the plugins of this repository and those written out of tree
# against the installed package (`find_package(foothold)`): there the plugin is built in
# FOOTHOLD_PLUGIN_DIR if set, else in <build>/plugins (give that folder to
# FOOTHOLD_PLUGIN_PATH), and `cmake --install` puts it in <prefix>/lib/foothold/plugins, where
# an installed `foothold` finds it when both share a prefix.
function(foothold_add_plugin name)
  cmake_parse_arguments(PLUGIN "" "" "SOURCES;LIBRARIES" ${ARGN})
  set(target foothold_${name})
  if(NOT FOOTHOLD_PLUGIN_DIR)
    set(FOOTHOLD_PLUGIN_DIR ${CMAKE_BINARY_DIR}/plugins)
  endif()
  include(GNUInstallDirs)
  add_library(${target} MODULE ${PLUGIN_SOURCES})
  target_link_libraries(${target} PRIVATE foothold::runtime ${PLUGIN_LIBRARIES})
  target_compile_options(${target} PRIVATE ${FOOTHOLD_WARNINGS})
  set_target_properties(${target} PROPERTIES PREFIX "lib" OUTPUT_NAME foothold_${name}
    LIBRARY_OUTPUT_DIRECTORY ${FOOTHOLD_PLUGIN_DIR} INSTALL_RPATH "$ORIGIN/../..")
  install(TARGETS ${target} LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}/foothold/plugins)
  # Default symbol visibility on purpose: hidden template instantiations give a plugin its
  # own typeinfo for library types (e.g. Simbody's cache Value<T>), and the library's
  # dynamic_casts then fail on them. RTLD_LOCAL keeps plugins' symbols apart anyway.
  set_property(GLOBAL APPEND PROPERTY FOOTHOLD_PLUGINS ${target})
endfunction()

# foothold_add_benchmark(NAME SOURCES... [LIBRARIES ...] [ARGS ...])
#
# A Google Benchmark executable that `make bench` builds and runs (figures on stdout).
function(foothold_add_benchmark name)
  cmake_parse_arguments(BENCH "" "" "SOURCES;LIBRARIES;ARGS" ${ARGN})
  if(NOT TARGET benchmark::benchmark)
    return()
  endif()
  add_executable(${name} ${BENCH_SOURCES})
  target_link_libraries(${name} PRIVATE benchmark::benchmark ${BENCH_LIBRARIES})
  target_compile_options(${name} PRIVATE ${FOOTHOLD_WARNINGS})
  set_property(GLOBAL APPEND PROPERTY FOOTHOLD_BENCHMARKS ${name})
endfunction()

# Defines `bench` (call once, after every benchmark is declared): builds and runs them all.
function(foothold_define_bench_target)
  get_property(benchmarks GLOBAL PROPERTY FOOTHOLD_BENCHMARKS)
  set(commands)
  foreach(name IN LISTS benchmarks)
    list(APPEND commands COMMAND $<TARGET_FILE:${name}>)
  endforeach()
  add_custom_target(bench ${commands} DEPENDS ${benchmarks} USES_TERMINAL VERBATIM
    COMMENT "running the benchmarks (Release builds give figures worth quoting)")
endfunction()
