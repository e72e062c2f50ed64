# An out-of-tree aippms field problem plugin: the smallest complete one (eight functions). Build it against
# an installed aippms with
#   cmake -S . -B build -G Ninja -DCMAKE_PREFIX_PATH=/path/to/aippms/prefix && cmake --build build
# then run  aippms run --plugin-path build/plugins --problem hotspots --belief gp --solver pomcp
cmake_minimum_required(VERSION 3.22)
project(hotspots LANGUAGES CXX)
set(CMAKE_BUILD_TYPE Release CACHE STRING "")
find_package(aippms 0.6 CONFIG REQUIRED)
aippms_add_plugin(hotspots SOURCES hotspots.cpp)
