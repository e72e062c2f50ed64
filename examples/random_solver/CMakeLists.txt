# An out-of-tree aippms solver plugin: `uniform`, a uniformly random feasible action (random_solver.cpp).
# Build it against an installed aippms with
#   cmake -S . -B build -G Ninja -DCMAKE_PREFIX_PATH=/path/to/aippms/prefix && cmake --build build
# then run  aippms run --plugin-path build/plugins --problem tiger --solver uniform
cmake_minimum_required(VERSION 3.22)
project(random_solver LANGUAGES CXX)
set(CMAKE_BUILD_TYPE Release CACHE STRING "")
find_package(aippms 0.6 CONFIG REQUIRED)
aippms_add_plugin(uniform SOURCES random_solver.cpp)
