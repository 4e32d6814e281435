# foothold robot model: URDF -> free-flyer rigid-body model (+ Simbody reference builder).
# Works standalone (cmake -S components/robot_model) and via add_subdirectory().
if(CMAKE_SOURCE_DIR STREQUAL CMAKE_CURRENT_SOURCE_DIR)
  cmake_minimum_required(VERSION 3.25)
  project(foothold_model CXX)
  set(CMAKE_CXX_STANDARD 17)
  set(CMAKE_CXX_STANDARD_REQUIRED ON)
  set(CMAKE_CXX_EXTENSIONS OFF)
  if(NOT CMAKE_BUILD_TYPE)
    set(CMAKE_BUILD_TYPE Release)
  endif()
  enable_testing()
endif()

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(urdfdom REQUIRED)
find_package(console_bridge REQUIRED)
find_package(tinyxml2 REQUIRED)
find_package(Simbody QUIET)
find_package(GTest QUIET)
find_package(benchmark QUIET)

set(_foothold_model_warnings -Wall -Wextra -Wpedantic)

add_library(foothold_model
  src/urdf_loader.cpp
  src/configuration.cpp
  src/kinematics.cpp
  src/dynamics.cpp
  src/rotor_inertia.cpp
  src/sole.cpp
  src/robot_description.cpp)
add_library(foothold::model ALIAS foothold_model)
target_include_directories(foothold_model PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(foothold_model
  PUBLIC Eigen3::Eigen
  PRIVATE urdfdom::urdfdom_model tinyxml2::tinyxml2 ${console_bridge_LIBRARIES})
target_include_directories(foothold_model SYSTEM PRIVATE ${urdfdom_INCLUDE_DIRS} ${console_bridge_INCLUDE_DIRS})
target_compile_features(foothold_model PUBLIC cxx_std_17)
target_compile_options(foothold_model PRIVATE ${_foothold_model_warnings})
set_target_properties(foothold_model PROPERTIES POSITION_INDEPENDENT_CODE ON)

# Reference model in Simbody, built from a RobotModel (used by tests, later by the Simbody plant).
if(Simbody_FOUND)
  add_library(foothold_simbody_model src/simbody_model.cpp)
  add_library(foothold::simbody_model ALIAS foothold_simbody_model)
  target_include_directories(foothold_simbody_model PUBLIC
    $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
  target_include_directories(foothold_simbody_model SYSTEM PUBLIC ${Simbody_INCLUDE_DIR})
  target_link_libraries(foothold_simbody_model PUBLIC foothold_model ${Simbody_LIBRARIES})
  target_compile_options(foothold_simbody_model PRIVATE ${_foothold_model_warnings})
  # Simbody 3.7's inline State code crashes (State::updU) when compiled with NDEBUG: every
  # user of this library compiles without it.
  target_compile_options(foothold_simbody_model PUBLIC -UNDEBUG)
  set_target_properties(foothold_simbody_model PROPERTIES POSITION_INDEPENDENT_CODE ON)
else()
  message(STATUS "foothold_model: Simbody not found, foothold_simbody_model and its tests are skipped")
endif()

# Where the shared robot descriptions live: $FOOTHOLD_SHARED_DIR at run time, else this default.
get_filename_component(_foothold_repo_root "${CMAKE_CURRENT_SOURCE_DIR}/../.." ABSOLUTE)

if(GTest_FOUND)
  set(_model_test_sources test/test_urdf_loading.cpp test/test_kinematics.cpp test/test_dynamics.cpp
      test/test_no_allocation.cpp test/test_robot_description.cpp)
  if(TARGET foothold_simbody_model)
    list(APPEND _model_test_sources test/test_simbody_comparison.cpp)
  endif()
  add_executable(foothold_robot_model_tests ${_model_test_sources})
  target_link_libraries(foothold_robot_model_tests PRIVATE foothold_model GTest::gtest GTest::gtest_main)
  if(TARGET foothold_simbody_model)
    target_link_libraries(foothold_robot_model_tests PRIVATE foothold_simbody_model)
    target_compile_definitions(foothold_robot_model_tests PRIVATE FOOTHOLD_HAVE_SIMBODY=1)
  endif()
  target_compile_definitions(foothold_robot_model_tests PRIVATE FOOTHOLD_SOURCE_DIR="${_foothold_repo_root}")
  target_compile_options(foothold_robot_model_tests PRIVATE ${_foothold_model_warnings})
  include(GoogleTest)
  gtest_discover_tests(foothold_robot_model_tests TEST_PREFIX "robot_model." DISCOVERY_TIMEOUT 60)
endif()

if(TARGET benchmark::benchmark)
  add_executable(foothold_robot_model_bench bench/model_bench.cpp)
  target_link_libraries(foothold_robot_model_bench PRIVATE foothold_model benchmark::benchmark)
  if(TARGET foothold_simbody_model)
    target_link_libraries(foothold_robot_model_bench PRIVATE foothold_simbody_model)
    target_compile_definitions(foothold_robot_model_bench PRIVATE FOOTHOLD_HAVE_SIMBODY=1)
  endif()
  target_compile_definitions(foothold_robot_model_bench PRIVATE FOOTHOLD_SOURCE_DIR="${_foothold_repo_root}")
  target_compile_options(foothold_robot_model_bench PRIVATE ${_foothold_model_warnings})
  # Part of the project's `bench` target when built inside foothold.
  set_property(GLOBAL APPEND PROPERTY FOOTHOLD_BENCHMARKS foothold_robot_model_bench)
endif()
