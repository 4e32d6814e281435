# The HQP solver components (plugins) around the solver library of components/hqp.
if(TARGET foothold::hqp)
  foothold_add_plugin(hqp_cascade SOURCES hqp_cascade.cpp LIBRARIES foothold::hqp)
  foothold_add_plugin(hqp_hcod SOURCES hqp_hcod.cpp LIBRARIES foothold::hqp)
endif()

# JSON front end of the solvers, for `foothold hqp solve`.
find_package(nlohmann_json 3 REQUIRED)
if(TARGET foothold::hqp)
  add_library(foothold_hqp_json STATIC hqp_json.cpp)
  target_include_directories(foothold_hqp_json PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(foothold_hqp_json PUBLIC foothold::hqp PRIVATE nlohmann_json::nlohmann_json)
  target_compile_options(foothold_hqp_json PRIVATE ${FOOTHOLD_WARNINGS})
endif()
