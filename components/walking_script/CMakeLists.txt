# walking_script: walking_command from a time schedule (lockstep runs without an operator).
# The schedule parser is a small core library (no DDS) with its own tests.
add_library(foothold_walking_schedule STATIC walking_script_schedule.cpp)
target_include_directories(foothold_walking_schedule PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_options(foothold_walking_schedule PRIVATE ${FOOTHOLD_WARNINGS})

add_executable(foothold_walking_schedule_tests test/walking_script_schedule_test.cpp)
target_link_libraries(foothold_walking_schedule_tests PRIVATE foothold_walking_schedule
  GTest::gtest_main)
target_compile_options(foothold_walking_schedule_tests PRIVATE ${FOOTHOLD_WARNINGS})
gtest_discover_tests(foothold_walking_schedule_tests TEST_PREFIX "walking_script.")

foothold_add_plugin(walking_script SOURCES walking_script.cpp LIBRARIES foothold_walking_schedule)
