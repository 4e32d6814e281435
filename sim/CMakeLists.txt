# sim/: robot descriptions, terrain scenes and the simulation helpers that need no DDS.
add_subdirectory(scene)
