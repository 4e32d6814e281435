# foothold_hqp: generic dense QP and lexicographic (hierarchical) QP solvers.
# Builds standalone or through add_subdirectory() from the top level.
if(CMAKE_SOURCE_DIR STREQUAL CMAKE_CURRENT_SOURCE_DIR)
  cmake_minimum_required(VERSION 3.25)
  project(foothold_hqp CXX)
  set(CMAKE_CXX_STANDARD 17)
  set(CMAKE_CXX_STANDARD_REQUIRED ON)
  enable_testing()
endif()

# The top level provides FOOTHOLD_WARNINGS; standalone builds use the same set.
if(DEFINED FOOTHOLD_WARNINGS)
  set(_foothold_hqp_warnings ${FOOTHOLD_WARNINGS})
else()
  set(_foothold_hqp_warnings -Wall -Wextra -Wpedantic -Wshadow -Wnon-virtual-dtor)
endif()

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(GTest)
find_package(benchmark QUIET)

add_library(foothold_hqp STATIC
  src/problem.cpp
  src/dense_qp.cpp
  src/cascade.cpp
  src/hcod.cpp
  src/reflectors.cpp)
add_library(foothold::hqp ALIAS foothold_hqp)
target_include_directories(foothold_hqp PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(foothold_hqp PUBLIC Eigen3::Eigen)
target_compile_features(foothold_hqp PUBLIC cxx_std_17)
target_compile_options(foothold_hqp PRIVATE ${_foothold_hqp_warnings})
# Vectorised reductions in the reflector kernels (reflectors.hpp): `omp simd` only, no runtime.
target_compile_options(foothold_hqp PRIVATE -fopenmp-simd)
# Linked into plugins (shared objects).
set_target_properties(foothold_hqp PROPERTIES POSITION_INDEPENDENT_CODE ON)

if(TARGET GTest::gtest_main)
  add_executable(foothold_hqp_tests
    test/test_support.cpp
    test/problem_test.cpp
    test/dense_qp_test.cpp
    test/cascade_test.cpp
    test/solver_examples_test.cpp
    test/hcod_test.cpp
    test/allocation_test.cpp)
  target_link_libraries(foothold_hqp_tests PRIVATE foothold::hqp GTest::gtest_main)
  target_compile_options(foothold_hqp_tests PRIVATE ${_foothold_hqp_warnings})
  # The randomised suites stay fast even in Debug builds.
  if(NOT CMAKE_BUILD_TYPE MATCHES "Rel")
    target_compile_options(foothold_hqp_tests PRIVATE -O2)
  endif()
  include(GoogleTest)
  gtest_discover_tests(foothold_hqp_tests TEST_PREFIX "hqp." DISCOVERY_TIMEOUT 60)
endif()

if(TARGET benchmark::benchmark)
  add_executable(foothold_hqp_bench bench/hqp_bench.cpp)
  target_link_libraries(foothold_hqp_bench PRIVATE foothold::hqp benchmark::benchmark)
  target_compile_options(foothold_hqp_bench PRIVATE ${_foothold_hqp_warnings})
  # Part of the project's `bench` target when built inside foothold.
  set_property(GLOBAL APPEND PROPERTY FOOTHOLD_BENCHMARKS foothold_hqp_bench)
endif()
