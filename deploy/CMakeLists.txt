find_package(urdfdom REQUIRED)   # the Foxglove channels draw the URDF's visuals
add_executable(foothold foothold_main.cpp record_commands.cpp foxglove_tap.cpp campaign.cpp
  describe_command.cpp)
target_link_libraries(foothold PRIVATE foothold::runtime foothold::model foothold::scene
  urdfdom::urdfdom_model)
target_compile_options(foothold PRIVATE ${FOOTHOLD_WARNINGS})
set_target_properties(foothold PROPERTIES INSTALL_RPATH "$ORIGIN/../${CMAKE_INSTALL_LIBDIR}")
install(TARGETS foothold RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
if(TARGET foothold_hqp_json)
  target_link_libraries(foothold PRIVATE foothold_hqp_json)
  target_compile_definitions(foothold PRIVATE FOOTHOLD_WITH_HQP=1)
endif()

# The replay page of `foothold view` (deploy/viewer): npm packages pinned in its
# package-lock.json, bundled by esbuild into one self-contained HTML template.
find_program(FOOTHOLD_NODE node)
find_program(FOOTHOLD_NPM npm)
set(FOOTHOLD_VIEWER_DIR ${CMAKE_CURRENT_SOURCE_DIR}/viewer)
set(FOOTHOLD_VIEWER_TEMPLATE ${CMAKE_BINARY_DIR}/share/foothold/viewer_template.html)
if(FOOTHOLD_NODE AND FOOTHOLD_NPM)
  add_custom_command(OUTPUT ${FOOTHOLD_VIEWER_DIR}/node_modules/.package-lock.json
    COMMAND ${FOOTHOLD_NPM} ci --no-audit --no-fund --loglevel=error
    WORKING_DIRECTORY ${FOOTHOLD_VIEWER_DIR}
    DEPENDS ${FOOTHOLD_VIEWER_DIR}/package.json ${FOOTHOLD_VIEWER_DIR}/package-lock.json
    COMMENT "npm ci (the replay page's pinned packages)" VERBATIM)
  file(GLOB viewer_sources CONFIGURE_DEPENDS ${FOOTHOLD_VIEWER_DIR}/src/*)
  add_custom_command(OUTPUT ${FOOTHOLD_VIEWER_TEMPLATE}
    COMMAND ${FOOTHOLD_NODE} build.mjs ${CMAKE_BINARY_DIR}/share/foothold
    WORKING_DIRECTORY ${FOOTHOLD_VIEWER_DIR}
    DEPENDS ${FOOTHOLD_VIEWER_DIR}/node_modules/.package-lock.json ${viewer_sources}
            ${FOOTHOLD_VIEWER_DIR}/build.mjs
    COMMENT "bundling the replay page" VERBATIM)
  add_custom_target(foothold_viewer ALL DEPENDS ${FOOTHOLD_VIEWER_TEMPLATE})
else()
  message(STATUS "Node.js or npm not found: `foothold view` will have no page template")
endif()
set(FOOTHOLD_VIEWER_DIR ${FOOTHOLD_VIEWER_DIR} PARENT_SCOPE)
install(FILES ${FOOTHOLD_VIEWER_TEMPLATE} DESTINATION ${CMAKE_INSTALL_DATADIR}/foothold OPTIONAL)

foothold_add_benchmark(foothold_recording_bench SOURCES bench/recording_bench.cpp)
if(TARGET foothold_recording_bench)
  target_compile_definitions(foothold_recording_bench PRIVATE
    FOOTHOLD_COMMAND="$<TARGET_FILE:foothold>" FOOTHOLD_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  add_dependencies(foothold_recording_bench foothold)
endif()
foothold_add_benchmark(foothold_process_split_bench SOURCES bench/process_split_bench.cpp)
if(TARGET foothold_process_split_bench)
  target_compile_definitions(foothold_process_split_bench PRIVATE
    FOOTHOLD_COMMAND="$<TARGET_FILE:foothold>" FOOTHOLD_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  add_dependencies(foothold_process_split_bench foothold)
endif()
