# An out-of-tree aippms problem plugin: the crying baby POMDP. Build it against an installed aippms with
#   cmake -S . -B build -G Ninja -DCMAKE_PREFIX_PATH=/path/to/aippms/prefix && cmake --build build
# then run  aippms run --plugin-path build/plugins --problem baby --solver pomcp
cmake_minimum_required(VERSION 3.22)
project(baby_problem LANGUAGES CXX)
set(CMAKE_BUILD_TYPE Release CACHE STRING "")
find_package(aippms 0.6 CONFIG REQUIRED)
aippms_add_plugin(baby SOURCES baby_problem.cpp)
