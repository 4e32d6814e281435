# herdt_pattern_generator: Herdt et al. 2010 velocity-reference walking MPC (core library,
# tests, benchmark, plot command) and its foothold plugin.
# Builds through add_subdirectory() from the top level (or any tree that adds ../hqp first).
if(DEFINED FOOTHOLD_WARNINGS)
  set(_pg_warnings ${FOOTHOLD_WARNINGS})
else()
  set(_pg_warnings -Wall -Wextra -Wpedantic -Wshadow -Wnon-virtual-dtor)
endif()

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(GTest)
find_package(benchmark QUIET)

add_library(foothold_walking STATIC src/pattern_generator.cpp)
add_library(foothold::walking ALIAS foothold_walking)
target_include_directories(foothold_walking PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(foothold_walking PUBLIC foothold::hqp Eigen3::Eigen)
target_compile_features(foothold_walking PUBLIC cxx_std_17)
target_compile_options(foothold_walking PRIVATE ${_pg_warnings})
# Linked into the plugin (a shared object).
set_target_properties(foothold_walking PROPERTIES POSITION_INDEPENDENT_CODE ON)

if(TARGET GTest::gtest_main)
  add_executable(foothold_pattern_generator_tests test/pattern_generator_test.cpp)
  target_link_libraries(foothold_pattern_generator_tests PRIVATE foothold::walking
    GTest::gtest_main)
  target_compile_options(foothold_pattern_generator_tests PRIVATE ${_pg_warnings})
  if(NOT CMAKE_BUILD_TYPE MATCHES "Rel")
    target_compile_options(foothold_pattern_generator_tests PRIVATE -O2)
  endif()
  include(GoogleTest)
  # The test names carry the `pattern_generator.` prefix themselves (suite name).
  gtest_discover_tests(foothold_pattern_generator_tests DISCOVERY_TIMEOUT 60)
endif()

if(TARGET benchmark::benchmark)
  add_executable(foothold_pattern_generator_bench bench/pattern_generator_bench.cpp)
  target_link_libraries(foothold_pattern_generator_bench PRIVATE foothold::walking
    benchmark::benchmark)
  if(TARGET foothold::scene)   # the 3D-footstep case needs the scene library (full tree)
    target_link_libraries(foothold_pattern_generator_bench PRIVATE foothold::scene)
    target_compile_definitions(foothold_pattern_generator_bench PRIVATE
      FOOTHOLD_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  endif()
  target_compile_options(foothold_pattern_generator_bench PRIVATE ${_pg_warnings})
  set_property(GLOBAL APPEND PROPERTY FOOTHOLD_BENCHMARKS foothold_pattern_generator_bench)
endif()

# Plot command: a straight-then-turn walk written as PNG images.
add_executable(foothold_walk_plot tools/walk_plot.cpp)
# The PNG canvas is the walk recorder's header-only one (target defined later in the tree).
target_link_libraries(foothold_walk_plot PRIVATE foothold::walking foothold_png_canvas)
target_compile_options(foothold_walk_plot PRIVATE ${_pg_warnings})

# The plugin needs the whole foothold tree (runtime, messages).
if(COMMAND foothold_add_plugin AND TARGET foothold::runtime)
  foothold_add_plugin(herdt_pattern_generator SOURCES herdt_pattern_generator.cpp
    LIBRARIES foothold_walking foothold::scene foothold::model)
endif()
