# The component API (headers) and the runtime: message registry, DDS node, plugin loader,
# deployment reader, executor. One shared library, linked by every plugin and tool.
add_library(foothold_runtime SHARED
  src/channel.cpp
  src/clock.cpp
  src/component.cpp
  src/dds_node.cpp
  src/deployment.cpp
  src/executor.cpp
  src/parameters.cpp
  src/plugin_loader.cpp
  src/sample_printer.cpp)
add_library(foothold::runtime ALIAS foothold_runtime)
target_include_directories(foothold_runtime PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(foothold_runtime PUBLIC foothold::msgs Threads::Threads
  PRIVATE tinyxml2::tinyxml2 ${CMAKE_DL_LIBS})
target_compile_definitions(foothold_runtime PRIVATE
  FOOTHOLD_DEFAULT_PLUGIN_DIR="${FOOTHOLD_PLUGIN_DIR}")
target_compile_options(foothold_runtime PRIVATE ${FOOTHOLD_WARNINGS})

foothold_add_benchmark(foothold_framework_bench SOURCES bench/framework_bench.cpp
  LIBRARIES foothold::runtime)
