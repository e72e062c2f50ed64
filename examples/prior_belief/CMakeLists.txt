# An out-of-tree aippms belief-model plugin: `prior`, the belief that never learns from observations
# (prior_belief.cpp). Build it against an installed aippms with
#   cmake -S . -B build -G Ninja -DCMAKE_PREFIX_PATH=/path/to/aippms/prefix && cmake --build build
# then run  aippms run --plugin-path build/plugins --problem tiger --belief prior --solver pomcp
cmake_minimum_required(VERSION 3.22)
project(prior_belief LANGUAGES CXX)
set(CMAKE_BUILD_TYPE Release CACHE STRING "")
find_package(aippms 0.6 CONFIG REQUIRED)
aippms_add_plugin(prior SOURCES prior_belief.cpp)
