# walk_recorder: records a walking run (walking_status) and writes its summary, a CSV and the
# figures 6-8 of Ramos et al. 2012. A core library (no DDS), its tests, and the plugin.

# Header-only raster canvas and PNG writer, for any figure-writing tool.
add_library(foothold_png_canvas INTERFACE)
add_library(foothold::png_canvas ALIAS foothold_png_canvas)
target_include_directories(foothold_png_canvas INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)

add_library(foothold_recorder STATIC src/walk_log.cpp)
add_library(foothold::recorder ALIAS foothold_recorder)
target_include_directories(foothold_recorder PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
  ${PROJECT_SOURCE_DIR}/interfaces/include)   # foothold/foot.hpp, header only
target_link_libraries(foothold_recorder PRIVATE foothold::png_canvas)
target_compile_options(foothold_recorder PRIVATE ${FOOTHOLD_WARNINGS})

foothold_add_plugin(walk_recorder SOURCES walk_recorder.cpp LIBRARIES foothold::recorder)

add_executable(foothold_walk_log_tests test/walk_log_test.cpp)
target_link_libraries(foothold_walk_log_tests PRIVATE foothold::recorder GTest::gtest_main)
target_compile_options(foothold_walk_log_tests PRIVATE ${FOOTHOLD_WARNINGS})
gtest_discover_tests(foothold_walk_log_tests TEST_PREFIX "walk_recorder.")

# Both plugins in an executor (lockstep, no DDS): walking_script's publications, the files
# the recorder writes at the end of a run, configure-time errors.
add_executable(foothold_walk_recorder_component_tests test/walk_recorder_component_test.cpp)
target_link_libraries(foothold_walk_recorder_component_tests PRIVATE foothold::runtime
  GTest::gtest_main)
target_compile_options(foothold_walk_recorder_component_tests PRIVATE ${FOOTHOLD_WARNINGS})
target_compile_definitions(foothold_walk_recorder_component_tests PRIVATE
  FOOTHOLD_PLUGIN_DIR="${FOOTHOLD_PLUGIN_DIR}")
add_dependencies(foothold_walk_recorder_component_tests foothold_walk_recorder
  foothold_walking_script)
gtest_discover_tests(foothold_walk_recorder_component_tests TEST_PREFIX "walk_recorder."
  PROPERTIES ENVIRONMENT "FOOTHOLD_PLUGIN_PATH=")
