foothold_add_plugin(simbody_pendulum SOURCES simbody_pendulum.cpp LIBRARIES foothold::simbody)
