# Framework tests. Test plugins are built apart from the shipped ones, into test_plugins/.
set(FOOTHOLD_TEST_PLUGIN_DIR ${CMAKE_BINARY_DIR}/test_plugins)
foreach(kind IN ITEMS constant_effort bad_abi no_symbol)
  string(TOUPPER ${kind} kind_upper)
  add_library(foothold_test_${kind} MODULE plugins/test_plugins.cpp)
  target_link_libraries(foothold_test_${kind} PRIVATE foothold::runtime)
  target_compile_definitions(foothold_test_${kind} PRIVATE FOOTHOLD_TEST_PLUGIN_${kind_upper})
  set_target_properties(foothold_test_${kind} PROPERTIES PREFIX "lib"
    OUTPUT_NAME foothold_test_${kind}
    LIBRARY_OUTPUT_DIRECTORY ${FOOTHOLD_TEST_PLUGIN_DIR} CXX_VISIBILITY_PRESET hidden)
endforeach()

add_executable(foothold_framework_tests deployment_test.cpp dds_node_test.cpp executor_test.cpp
  lockstep_ring_test.cpp plugin_test.cpp saved_state_io_test.cpp)
target_link_libraries(foothold_framework_tests PRIVATE foothold::runtime Eigen3::Eigen GTest::gtest_main)
target_compile_options(foothold_framework_tests PRIVATE ${FOOTHOLD_WARNINGS} -Wno-mismatched-new-delete)
target_compile_definitions(foothold_framework_tests PRIVATE
  FOOTHOLD_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  FOOTHOLD_PLUGIN_DIR="${FOOTHOLD_PLUGIN_DIR}"
  FOOTHOLD_TEST_PLUGIN_DIR="${FOOTHOLD_TEST_PLUGIN_DIR}")
get_property(shipped_plugins GLOBAL PROPERTY FOOTHOLD_PLUGINS)
add_dependencies(foothold_framework_tests ${shipped_plugins}
  foothold_test_constant_effort foothold_test_bad_abi foothold_test_no_symbol)
gtest_discover_tests(foothold_framework_tests TEST_PREFIX "framework."
  PROPERTIES ENVIRONMENT "FOOTHOLD_PLUGIN_PATH=")

add_executable(foothold_recording_tests mcap_test.cpp)
target_link_libraries(foothold_recording_tests PRIVATE foothold::runtime GTest::gtest_main)
target_compile_options(foothold_recording_tests PRIVATE ${FOOTHOLD_WARNINGS} -Wno-mismatched-new-delete)
target_include_directories(foothold_recording_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
gtest_discover_tests(foothold_recording_tests TEST_PREFIX "recording.")

# Whole-system tests through the `foothold` command, in a private network namespace.
add_test(NAME system.one_vs_three_processes
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/netns_run.sh ${CMAKE_CURRENT_SOURCE_DIR}/multiprocess_test.sh
          $<TARGET_FILE:foothold> ${CMAKE_CURRENT_SOURCE_DIR}/deployments/pipeline3.xml)
add_test(NAME system.recordings_survive_kill_and_reject_bad_input
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/netns_run.sh ${CMAKE_CURRENT_SOURCE_DIR}/record_test.sh
          $<TARGET_FILE:foothold> ${PROJECT_SOURCE_DIR}/deploy/walk_flat.xml)
add_test(NAME system.swapped_walks_record_identically
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/netns_run.sh ${CMAKE_CURRENT_SOURCE_DIR}/swap_record_test.sh
          $<TARGET_FILE:foothold> ${PROJECT_SOURCE_DIR}/deploy/walk_flat.xml)
add_test(NAME system.exit_codes_help_and_signals
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/netns_run.sh ${CMAKE_CURRENT_SOURCE_DIR}/exit_codes_test.sh
          $<TARGET_FILE:foothold> ${PROJECT_SOURCE_DIR}/deploy)
add_test(NAME system.accept_requests_false_refuses_tools
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/netns_run.sh ${CMAKE_CURRENT_SOURCE_DIR}/accept_requests_test.sh
          $<TARGET_FILE:foothold> ${CMAKE_CURRENT_SOURCE_DIR}/deployments/pendulum_realtime.xml)
add_test(NAME system.lost_peer_is_reported
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/netns_run.sh ${CMAKE_CURRENT_SOURCE_DIR}/lost_peer_test.sh
          $<TARGET_FILE:foothold> ${CMAKE_CURRENT_SOURCE_DIR}/deployments/pendulum_realtime.xml)
add_test(NAME system.safe_command_on_controller_faults
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/netns_run.sh ${CMAKE_CURRENT_SOURCE_DIR}/command_loss_test.sh
          $<TARGET_FILE:foothold> ${PROJECT_SOURCE_DIR}/deploy/walk_on_command.xml)
set_tests_properties(system.safe_command_on_controller_faults PROPERTIES TIMEOUT 300
  ENVIRONMENT "TRIALS=6")
# DDS Security; with the Cyclone DDS peer (test/cyclone) as a stranger too when it is built.
add_test(NAME system.security_keeps_strangers_out
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/netns_run.sh ${CMAKE_CURRENT_SOURCE_DIR}/security_test.sh
          $<TARGET_FILE:foothold> ${PROJECT_SOURCE_DIR}/deploy/walk_flat_secure.xml
          $<$<TARGET_EXISTS:cyclone_peer>:$<TARGET_FILE:cyclone_peer>>)
set_tests_properties(system.security_keeps_strangers_out PROPERTIES TIMEOUT 180)
add_test(NAME system.campaign_table_and_csv
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/netns_run.sh ${CMAKE_CURRENT_SOURCE_DIR}/campaign_test.sh
          $<TARGET_FILE:foothold> ${PROJECT_SOURCE_DIR}/deploy/stand_flat.xml)
set_tests_properties(system.campaign_table_and_csv PROPERTIES TIMEOUT 120)
add_test(NAME system.isolated_solver_records_like_one_process
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/netns_run.sh ${CMAKE_CURRENT_SOURCE_DIR}/isolate_test.sh
          $<TARGET_FILE:foothold> ${PROJECT_SOURCE_DIR}/deploy/walk_flat.xml)
set_tests_properties(system.isolated_solver_records_like_one_process PROPERTIES TIMEOUT 240)
# The components' READMEs list the ports and parameters their plugins declare.
add_test(NAME docs.component_readmes_match_their_plugins
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/component_docs_test.sh $<TARGET_FILE:foothold> ${PROJECT_SOURCE_DIR})
# The SDK: install this build, build test/sdk's component out of tree against it, run it.
add_test(NAME system.out_of_tree_plugin_against_installed_sdk
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/netns_run.sh ${CMAKE_CURRENT_SOURCE_DIR}/sdk_test.sh
          ${CMAKE_BINARY_DIR} ${PROJECT_SOURCE_DIR})
set_tests_properties(system.out_of_tree_plugin_against_installed_sdk PROPERTIES TIMEOUT 300)
add_test(NAME system.lockstep_peer_loss_is_named
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/netns_run.sh ${CMAKE_CURRENT_SOURCE_DIR}/lockstep_peer_loss_test.sh
          $<TARGET_FILE:foothold> ${PROJECT_SOURCE_DIR}/deploy/walk_flat.xml)
set_tests_properties(system.lockstep_peer_loss_is_named PROPERTIES TIMEOUT 120)
add_test(NAME system.realtime_walk_in_two_and_three_processes
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/netns_run.sh ${CMAKE_CURRENT_SOURCE_DIR}/realtime_split_test.sh
          $<TARGET_FILE:foothold> ${PROJECT_SOURCE_DIR}/deploy/walk_obstacles.xml)
set_tests_properties(system.realtime_walk_in_two_and_three_processes PROPERTIES TIMEOUT 240)
# Every walking component swapped mid-walk for the same plugin rebuilt: the walk records as
# if nothing happened (state handed over), in one process and across processes (the plant).
add_test(NAME system.each_component_swaps_mid_walk_with_its_state
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/netns_run.sh ${CMAKE_CURRENT_SOURCE_DIR}/swap_each_test.sh
          $<TARGET_FILE:foothold> ${PROJECT_SOURCE_DIR}/deploy/walk_obstacles.xml
          $<TARGET_FILE_DIR:foothold_simbody_plant>
          pattern_generator=herdt_pattern_generator detector=fcl_contact_detector
          stack=dynamic_task_stack plant=simbody_plant)
set_tests_properties(system.each_component_swaps_mid_walk_with_its_state PROPERTIES TIMEOUT 300)
# Two "hosts" (network namespaces joined by a veth pair), transport lan: creates its own
# namespaces, so it does not run under netns_run.sh.
add_test(NAME system.walk_over_two_hosts
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/two_hosts_test.sh
          $<TARGET_FILE:foothold> ${PROJECT_SOURCE_DIR}/deploy/walk_obstacles.xml)
set_tests_properties(system.walk_over_two_hosts PROPERTIES TIMEOUT 300 SKIP_RETURN_CODE 77)
# The default deployment (what `./setup.sh run` runs): the paper's walk over the obstacles.
add_test(NAME system.default_deployment_runs
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/netns_run.sh $<TARGET_FILE:foothold> run
          ${PROJECT_SOURCE_DIR}/deploy/walk_obstacles.xml)
add_test(NAME system.stand_flat_deployment_runs
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/netns_run.sh $<TARGET_FILE:foothold> run
          ${PROJECT_SOURCE_DIR}/deploy/stand_flat.xml)
add_test(NAME system.pendulum_deployment_runs
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/netns_run.sh $<TARGET_FILE:foothold> run
          ${PROJECT_SOURCE_DIR}/deploy/pendulum_hold.xml)
set_tests_properties(system.one_vs_three_processes system.lost_peer_is_reported
  system.recordings_survive_kill_and_reject_bad_input system.swapped_walks_record_identically
  system.exit_codes_help_and_signals system.accept_requests_false_refuses_tools
  system.default_deployment_runs system.stand_flat_deployment_runs system.pendulum_deployment_runs
  PROPERTIES TIMEOUT 120)
# A fall ends the run with a verdict, not an error: these runs must see none.
set_tests_properties(system.default_deployment_runs system.stand_flat_deployment_runs PROPERTIES
  FAIL_REGULAR_EXPRESSION "verdict|FAILED|ENDED EARLY")

# The shipped schema accepts every shipped deployment (keeps the XSD honest).
find_program(XMLLINT xmllint)
if(XMLLINT)
  file(GLOB shipped_deployments ${PROJECT_SOURCE_DIR}/deploy/*.xml
       ${CMAKE_CURRENT_SOURCE_DIR}/deployments/*.xml)
  add_test(NAME deploy.schema_accepts_shipped_deployments
    COMMAND ${XMLLINT} --noout --schema ${PROJECT_SOURCE_DIR}/deploy/deployment.xsd
            ${shipped_deployments})
endif()

add_test(NAME system.dds_tools
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/netns_run.sh ${CMAKE_CURRENT_SOURCE_DIR}/tools_test.sh
          $<TARGET_FILE:foothold> ${CMAKE_CURRENT_SOURCE_DIR}/deployments/pendulum_realtime.xml
          ${FOOTHOLD_TEST_PLUGIN_DIR}/libfoothold_test_constant_effort.so)
set_tests_properties(system.dds_tools PROPERTIES TIMEOUT 120)
add_subdirectory(cyclone)

add_test(NAME system.launch_leaves_no_orphans
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/netns_run.sh ${CMAKE_CURRENT_SOURCE_DIR}/launch_orphans_test.sh
          $<TARGET_FILE:foothold> ${CMAKE_CURRENT_SOURCE_DIR}/deployments/pendulum_realtime.xml)
# Timing-sensitive (shutdown within 5 s, loss noticed within about a second): never run next
# to the CPU-heavy walking tests under `ctest -j`.
set_tests_properties(system.launch_leaves_no_orphans PROPERTIES TIMEOUT 60 RUN_SERIAL TRUE)
set_tests_properties(system.lost_peer_is_reported PROPERTIES RUN_SERIAL TRUE)
if(TARGET foothold_hqp_cascade)
  add_dependencies(foothold_framework_tests foothold_hqp_cascade)
endif()

if(TARGET foothold_herdt_pattern_generator)
  add_test(NAME system.walk_command_steers_the_pattern_generator
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/netns_run.sh ${CMAKE_CURRENT_SOURCE_DIR}/walk_cli_test.sh
            $<TARGET_FILE:foothold> ${PROJECT_SOURCE_DIR}/deploy/pattern_generator.xml)
  set_tests_properties(system.walk_command_steers_the_pattern_generator PROPERTIES TIMEOUT 90)
endif()
if(TARGET foothold_herdt_pattern_generator)
  add_dependencies(foothold_framework_tests foothold_herdt_pattern_generator)
endif()

# The replay page, decoded in node and drawn in a real browser (skipped, and said so, when
# chromium cannot start). Screenshots: build/viewer_screenshots/view_t1.png, view_t2.png.
if(FOOTHOLD_NODE AND TARGET foothold_viewer)
  add_test(NAME system.replay_page_decodes_and_draws_the_walk
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/netns_run.sh ${CMAKE_CURRENT_SOURCE_DIR}/viewer_test.sh
            $<TARGET_FILE:foothold> ${PROJECT_SOURCE_DIR}/deploy/walk_flat.xml ${FOOTHOLD_VIEWER_DIR}
            ${CMAKE_BINARY_DIR}/viewer_screenshots)
  set_tests_properties(system.replay_page_decodes_and_draws_the_walk PROPERTIES
    TIMEOUT 300 SKIP_RETURN_CODE 77)
endif()

# Mutation fuzzing of the text inputs (deployment, scene, URDF, HQP JSON).
if(TARGET foothold_hqp_json)
  add_executable(foothold_parser_fuzz_tests parser_fuzz_test.cpp cdr_fuzz_test.cpp)
  target_link_libraries(foothold_parser_fuzz_tests PRIVATE foothold::runtime foothold::scene
    foothold::model foothold_hqp_json GTest::gtest_main)
  target_compile_options(foothold_parser_fuzz_tests PRIVATE ${FOOTHOLD_WARNINGS})
  target_compile_definitions(foothold_parser_fuzz_tests PRIVATE FOOTHOLD_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  gtest_discover_tests(foothold_parser_fuzz_tests TEST_PREFIX "fuzz.")
endif()
