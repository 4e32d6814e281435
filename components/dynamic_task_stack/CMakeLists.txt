# dynamic_task_stack: the walking stack of tasks of the paper (sections II and IV): a core
# library without DDS (decoupled dynamics, tasks, foot-rotation heuristics, the walking stack)
# and the plugin.
add_library(foothold_stack STATIC src/foot_rotation.cpp src/decoupled_dynamics.cpp
  src/tasks.cpp src/formulation.cpp src/stack_tasks.cpp src/walking_supervisor.cpp src/walking_stack.cpp)
add_library(foothold::stack ALIAS foothold_stack)
target_include_directories(foothold_stack PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
  ${PROJECT_SOURCE_DIR}/interfaces/include)   # foothold/foot.hpp, header only
target_link_libraries(foothold_stack PUBLIC Eigen3::Eigen foothold::hqp foothold::model)
set_target_properties(foothold_stack PROPERTIES POSITION_INDEPENDENT_CODE ON)
target_compile_options(foothold_stack PRIVATE ${FOOTHOLD_WARNINGS})

add_executable(foothold_task_stack_tests test/foot_rotation_test.cpp test/decoupled_dynamics_test.cpp
  test/formulation_test.cpp test/tasks_test.cpp test/walking_stack_test.cpp)
target_link_libraries(foothold_task_stack_tests PRIVATE foothold::stack foothold::model
  GTest::gtest_main)
target_compile_definitions(foothold_task_stack_tests PRIVATE FOOTHOLD_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_compile_options(foothold_task_stack_tests PRIVATE ${FOOTHOLD_WARNINGS})
gtest_discover_tests(foothold_task_stack_tests TEST_PREFIX "task_stack.")

# Its own executable: it replaces malloc and operator new to count allocations.
add_executable(foothold_task_stack_allocation_tests test/allocation_test.cpp)
target_link_libraries(foothold_task_stack_allocation_tests PRIVATE foothold::stack foothold::model
  GTest::gtest_main)
target_compile_definitions(foothold_task_stack_allocation_tests PRIVATE FOOTHOLD_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_include_directories(foothold_task_stack_allocation_tests PRIVATE ${PROJECT_SOURCE_DIR}/test)   # support/
# (the counter's operator new takes glibc's malloc, which free() matches: the warning is wrong here)
target_compile_options(foothold_task_stack_allocation_tests PRIVATE ${FOOTHOLD_WARNINGS} -Wno-mismatched-new-delete)
gtest_discover_tests(foothold_task_stack_allocation_tests TEST_PREFIX "task_stack.")

foothold_add_plugin(dynamic_task_stack SOURCES dynamic_task_stack.cpp
  LIBRARIES foothold::stack foothold::model)
if(TARGET foothold_plant_tests)   # test/plant/inverse_dynamics_stand_test.cpp loads the plugins
  add_dependencies(foothold_plant_tests foothold_dynamic_task_stack)
  if(TARGET foothold_hqp_cascade)
    add_dependencies(foothold_plant_tests foothold_hqp_cascade foothold_hqp_hcod)
  endif()
endif()

# Controller tick (stack + HQP solve) and the walk's real-time factor (part of `make bench`).
if(COMMAND foothold_add_benchmark AND TARGET foothold_plant)
  foothold_add_benchmark(foothold_walking_stack_bench SOURCES bench/walking_stack_bench.cpp
    LIBRARIES foothold::stack foothold::hqp foothold_plant foothold::runtime)
  if(TARGET foothold_walking_stack_bench)
    target_compile_definitions(foothold_walking_stack_bench PRIVATE FOOTHOLD_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  endif()
endif()
