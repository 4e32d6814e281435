# simbody_plant: the humanoid plant. A core library (no DDS: Simbody + robot model + scene)
# and the thin plugin over it; the tests live in test/plant/, the benchmark in bench/.
find_package(urdfdom REQUIRED)

add_library(foothold_plant STATIC src/plant_core.cpp src/command_loss.cpp)
add_library(foothold::plant ALIAS foothold_plant)
target_include_directories(foothold_plant PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(foothold_plant
  PUBLIC foothold_scene foothold_model
  PRIVATE foothold_simbody_model foothold::simbody urdfdom::urdfdom_model tinyxml2::tinyxml2)
target_include_directories(foothold_plant SYSTEM PRIVATE ${urdfdom_INCLUDE_DIRS})
target_compile_options(foothold_plant PRIVATE ${FOOTHOLD_WARNINGS})

foothold_add_plugin(simbody_plant SOURCES simbody_plant.cpp LIBRARIES foothold_plant foothold::simbody)

# Tests of the plant (test/plant/), named plant.*
set(_plant_test_dir ${PROJECT_SOURCE_DIR}/test/plant)
if(EXISTS ${_plant_test_dir})
  file(GLOB _plant_test_sources CONFIGURE_DEPENDS ${_plant_test_dir}/*.cpp)
  add_executable(foothold_plant_tests ${_plant_test_sources})
  target_link_libraries(foothold_plant_tests PRIVATE foothold_plant foothold_simbody_model
    foothold::simbody foothold::runtime GTest::gtest_main)
  target_compile_options(foothold_plant_tests PRIVATE ${FOOTHOLD_WARNINGS} -Wno-mismatched-new-delete)
  target_compile_definitions(foothold_plant_tests PRIVATE
    FOOTHOLD_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    FOOTHOLD_PLUGIN_DIR="${FOOTHOLD_PLUGIN_DIR}")
  add_dependencies(foothold_plant_tests foothold_simbody_plant foothold_joint_pd)
  gtest_discover_tests(foothold_plant_tests TEST_PREFIX "plant." DISCOVERY_TIMEOUT 60
    PROPERTIES ENVIRONMENT "FOOTHOLD_PLUGIN_PATH=" TIMEOUT 600)
endif()

# Real-time factor standing on flat ground and on random obstacles (part of `make bench`).
if(COMMAND foothold_add_benchmark)
  foothold_add_benchmark(foothold_plant_bench SOURCES bench/plant_bench.cpp LIBRARIES foothold_plant)
elseif(TARGET benchmark::benchmark)
  add_executable(foothold_plant_bench bench/plant_bench.cpp)
  target_link_libraries(foothold_plant_bench PRIVATE foothold_plant benchmark::benchmark)
  target_compile_options(foothold_plant_bench PRIVATE ${FOOTHOLD_WARNINGS})
  if(TARGET bench)
    add_dependencies(bench foothold_plant_bench)
  endif()
endif()
if(TARGET foothold_plant_bench)
  target_compile_definitions(foothold_plant_bench PRIVATE FOOTHOLD_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endif()
