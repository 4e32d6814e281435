cmake_minimum_required(VERSION 3.25)
project(foothold VERSION 0.1.0 LANGUAGES C CXX)

# foothold: a real-time component framework for humanoid walking on non-planar ground
# (Ramos, Mansard, Stasse, Soueres, Humanoids 2012). See README.md for the layout.

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
include(GNUInstallDirs)
set(FOOTHOLD_INSTALL_PLUGIN_DIR ${CMAKE_INSTALL_LIBDIR}/foothold/plugins)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
endif()

# Everything the executor loads lands in one folder, so that plugins are found next to it.
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
set(CMAKE_LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)
set(FOOTHOLD_PLUGIN_DIR ${CMAKE_LIBRARY_OUTPUT_DIRECTORY})

# Optional: code for this machine's CPU (AVX2, FMA, AVX-512 where it has them); the binaries
# then run only on CPUs like it. Eigen's alignment stays at 16 bytes, the ABI of the Debian
# libraries built against Eigen with SSE2 (FCL), so Eigen types still cross into them.
option(FOOTHOLD_NATIVE_ARCH "compile for this machine's CPU (-march=native)" OFF)
if(FOOTHOLD_NATIVE_ARCH)
  add_compile_options(-march=native)
  add_compile_definitions(EIGEN_MAX_ALIGN_BYTES=16)
endif()

# Optional: AddressSanitizer + UndefinedBehaviorSanitizer, for the fuzz tests
# (`foothold_parser_fuzz_tests`; the allocation-counting tests replace malloc and are not
# for such a build).
option(FOOTHOLD_SANITIZE "build with -fsanitize=address,undefined" OFF)
if(FOOTHOLD_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

# Warnings for our own code only (generated DDS code is compiled without -Werror-class flags).
set(FOOTHOLD_WARNINGS -Wall -Wextra -Wpedantic -Wshadow -Wnon-virtual-dtor -Wno-psabi)

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(fastcdr REQUIRED)
find_package(fastrtps 2.9 REQUIRED)
find_package(tinyxml2 REQUIRED)
find_package(Threads REQUIRED)
find_package(GTest REQUIRED)
find_package(benchmark QUIET)
find_program(FASTDDSGEN fastddsgen REQUIRED)
find_package(Simbody REQUIRED)
find_package(ZLIB REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(ZSTD REQUIRED IMPORTED_TARGET libzstd)

# Simbody 3.7 (Debian) + NDEBUG in the code that includes its headers crashes inside
# State::updU (inline StateImpl code out of step with the library; reproduced with a
# 20-line program). Everything that uses Simbody links this target, which undefines NDEBUG.
add_library(foothold_simbody INTERFACE)
add_library(foothold::simbody ALIAS foothold_simbody)
target_include_directories(foothold_simbody SYSTEM INTERFACE ${Simbody_INCLUDE_DIR})
target_link_libraries(foothold_simbody INTERFACE ${Simbody_LIBRARIES})
target_compile_options(foothold_simbody INTERFACE -UNDEBUG)

enable_testing()
include(GoogleTest)

include(cmake/FootholdPlugin.cmake)

add_subdirectory(idl)
add_subdirectory(interfaces)
add_subdirectory(sim)
foreach(component_dir IN ITEMS hqp hqp_solver herdt_pattern_generator robot_model joint_pd effort_limiter simbody_pendulum simbody_plant dynamic_task_stack fcl_contact_detector walking_script walk_recorder)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/components/${component_dir}/CMakeLists.txt)
    add_subdirectory(components/${component_dir})
  endif()
endforeach()
if(TARGET foothold_plant_tests)   # test/plant/walk_test.cpp loads the walking deployment's plugins
  add_dependencies(foothold_plant_tests foothold_herdt_pattern_generator foothold_walking_script
    foothold_walk_recorder foothold_fcl_contact_detector foothold_dynamic_task_stack
    foothold_hqp_hcod foothold_hqp_cascade)
endif()
add_subdirectory(deploy)
add_subdirectory(test)

# `make bench` builds every benchmark and runs them one after the other.
foothold_define_bench_target()

# The SDK: `cmake --install` puts the headers, the runtime and message libraries, the plugins,
# the `foothold` command (each target installs itself), the shipped deployments with their
# robots and scenes, and the CMake package that find_package(foothold) reads.
include(CMakePackageConfigHelpers)
set(foothold_cmake_dir ${CMAKE_INSTALL_LIBDIR}/cmake/foothold)
install(EXPORT footholdTargets NAMESPACE foothold:: DESTINATION ${foothold_cmake_dir})
configure_package_config_file(cmake/footholdConfig.cmake.in
  ${CMAKE_BINARY_DIR}/footholdConfig.cmake INSTALL_DESTINATION ${foothold_cmake_dir}
  PATH_VARS CMAKE_INSTALL_INCLUDEDIR FOOTHOLD_INSTALL_PLUGIN_DIR)
write_basic_package_version_file(${CMAKE_BINARY_DIR}/footholdConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_BINARY_DIR}/footholdConfig.cmake ${CMAKE_BINARY_DIR}/footholdConfigVersion.cmake
  cmake/FootholdPlugin.cmake DESTINATION ${foothold_cmake_dir})
install(DIRECTORY deploy/ DESTINATION ${CMAKE_INSTALL_DATADIR}/foothold/deploy
  FILES_MATCHING PATTERN "*.xml" PATTERN "*.xsd" PATTERN "viewer" EXCLUDE PATTERN "bench" EXCLUDE)
install(DIRECTORY sim/robots sim/scenes DESTINATION ${CMAKE_INSTALL_DATADIR}/foothold/sim)
