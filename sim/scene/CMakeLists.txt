# foothold_scene: terrain scene files (XML) -> terrain primitives, and point-vs-terrain queries.
# Pure geometry (Eigen + tinyxml2): no Simbody, no DDS.
add_library(foothold_scene STATIC src/scene.cpp src/terrain.cpp)
add_library(foothold::scene ALIAS foothold_scene)
target_include_directories(foothold_scene PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(foothold_scene PUBLIC Eigen3::Eigen PRIVATE tinyxml2::tinyxml2)
target_compile_options(foothold_scene PRIVATE ${FOOTHOLD_WARNINGS})
