find_package(Simbody REQUIRED)
foothold_add_plugin(simbody_pendulum SOURCES simbody_pendulum.cpp
  LIBRARIES ${Simbody_LIBRARIES})
target_include_directories(foothold_simbody_pendulum SYSTEM PRIVATE ${Simbody_INCLUDE_DIR})
