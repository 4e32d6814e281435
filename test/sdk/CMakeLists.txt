# A component written out of this repository, against the installed SDK: what a user does
# (test/sdk_test.sh builds it against `cmake --install` of the build under test).
cmake_minimum_required(VERSION 3.25)
project(foothold_sdk_example LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)

find_package(foothold 0.1 REQUIRED)
foothold_add_plugin(gain SOURCES gain.cpp)
