# fcl_contact_detector: which sole points touch the terrain (FCL queries against the scene).
# A core library (no DDS) with its tests, and the component.
find_package(fcl 0.7 REQUIRED)
add_library(foothold_contacts STATIC src/contact_detector.cpp)
add_library(foothold::contacts ALIAS foothold_contacts)
target_include_directories(foothold_contacts PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(foothold_contacts PUBLIC foothold_scene Eigen3::Eigen PRIVATE fcl)
target_compile_options(foothold_contacts PRIVATE ${FOOTHOLD_WARNINGS})

add_executable(foothold_contact_detector_tests test/contact_detector_test.cpp)
target_link_libraries(foothold_contact_detector_tests PRIVATE foothold::contacts GTest::gtest_main)
target_compile_options(foothold_contact_detector_tests PRIVATE ${FOOTHOLD_WARNINGS})
gtest_discover_tests(foothold_contact_detector_tests TEST_PREFIX "contact_detector.")

foothold_add_plugin(fcl_contact_detector SOURCES fcl_contact_detector.cpp
  LIBRARIES foothold::contacts foothold::model)
if(TARGET foothold_plant_tests)   # test/plant/detector_stand_test.cpp loads the plugin
  add_dependencies(foothold_plant_tests foothold_fcl_contact_detector)
endif()
