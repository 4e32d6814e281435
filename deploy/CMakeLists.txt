add_executable(foothold foothold_main.cpp)
target_link_libraries(foothold PRIVATE foothold::runtime)
target_compile_options(foothold PRIVATE ${FOOTHOLD_WARNINGS})
