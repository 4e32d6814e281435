# The component API (headers) and the runtime: message registry, DDS node, plugin loader,
# deployment reader, executor. One shared library, linked by every plugin and tool.
# The IDL text of every topic type, for the MCAP schemas of recordings.
set(idl_sources)
foreach(idl IN LISTS FOOTHOLD_IDL_FILES)
  list(APPEND idl_sources ${PROJECT_SOURCE_DIR}/idl/${idl}.idl)
endforeach()
set(idl_text_cpp ${CMAKE_BINARY_DIR}/generated/idl_text.cpp)
add_custom_command(OUTPUT ${idl_text_cpp}
  COMMAND ${CMAKE_COMMAND} "-DOUTPUT=${idl_text_cpp}" "-DIDL_FILES=${idl_sources}"
          -P ${PROJECT_SOURCE_DIR}/cmake/EmbedIdl.cmake
  DEPENDS ${idl_sources} ${PROJECT_SOURCE_DIR}/cmake/EmbedIdl.cmake
  COMMENT "embedding the IDL text" VERBATIM)

add_library(foothold_runtime SHARED
  ${idl_text_cpp}
  src/channel.cpp
  src/clock.cpp
  src/component.cpp
  src/dds_node.cpp
  src/deployment.cpp
  src/executor.cpp
  src/lockstep_ring.cpp
  src/mcap.cpp
  src/recorder.cpp
  src/recording.cpp
  src/sample_check.cpp
  src/security.cpp
  src/parameters.cpp
  src/plugin_loader.cpp
  src/sample_printer.cpp)
add_library(foothold::runtime ALIAS foothold_runtime)
target_include_directories(foothold_runtime PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
# Eigen: saved_state_io.hpp, a public header, reads and writes Eigen matrices.
target_link_libraries(foothold_runtime PUBLIC foothold::msgs Threads::Threads Eigen3::Eigen
  PRIVATE tinyxml2::tinyxml2 ${CMAKE_DL_LIBS} PkgConfig::ZSTD ZLIB::ZLIB)
target_compile_options(foothold_runtime PRIVATE ${FOOTHOLD_WARNINGS})
set_target_properties(foothold_runtime PROPERTIES EXPORT_NAME runtime INSTALL_RPATH "$ORIGIN")
install(TARGETS foothold_runtime EXPORT footholdTargets
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(DIRECTORY include/foothold DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})

foothold_add_benchmark(foothold_framework_bench SOURCES bench/framework_bench.cpp
  LIBRARIES foothold::runtime)
