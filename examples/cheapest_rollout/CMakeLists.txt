# An out-of-tree aippms plugin: build it against an installed aippms with
#   cmake -S . -B build -G Ninja -DCMAKE_PREFIX_PATH=/path/to/aippms/prefix && cmake --build build
# then run  aippms list --plugin-path build/plugins
cmake_minimum_required(VERSION 3.22)
project(cheapest_rollout LANGUAGES CXX)
set(CMAKE_BUILD_TYPE Release CACHE STRING "")
find_package(aippms 0.6 CONFIG REQUIRED)
aippms_add_plugin(cheapest SOURCES cheapest_rollout.cpp)
