# foothold_add_plugin(NAME SOURCES... [LIBRARIES ...])
#
# Builds the component plugin `libfoothold_<NAME>.so` in the plugin folder: a shared library
# that exports the C factory of interfaces/include/foothold/plugin.hpp. The runtime and the
# message types are linked, never copied into the plugin, so unloading a plugin cannot take a
# registered DDS type support with it.
function(foothold_add_plugin name)
  cmake_parse_arguments(PLUGIN "" "" "SOURCES;LIBRARIES" ${ARGN})
  set(target foothold_${name})
  add_library(${target} MODULE ${PLUGIN_SOURCES})
  target_link_libraries(${target} PRIVATE foothold::runtime ${PLUGIN_LIBRARIES})
  target_compile_options(${target} PRIVATE ${FOOTHOLD_WARNINGS})
  set_target_properties(${target} PROPERTIES PREFIX "lib" OUTPUT_NAME foothold_${name}
    LIBRARY_OUTPUT_DIRECTORY ${FOOTHOLD_PLUGIN_DIR}
    CXX_VISIBILITY_PRESET hidden)
  set_property(GLOBAL APPEND PROPERTY FOOTHOLD_PLUGINS ${target})
endfunction()
