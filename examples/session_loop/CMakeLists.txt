# A program that drives a planner session through the installed aippms package (session_loop.cpp). Build it
# against an installed aippms with
#   cmake -S . -B build -G Ninja -DCMAKE_PREFIX_PATH=/path/to/aippms/prefix && cmake --build build
# then run  build/session_loop --problem tiger --trials 3 --seed 3
cmake_minimum_required(VERSION 3.22)
project(session_loop LANGUAGES CXX)
set(CMAKE_BUILD_TYPE Release CACHE STRING "")
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
find_package(aippms 0.6 CONFIG REQUIRED)
add_executable(session_loop session_loop.cpp)
target_link_libraries(session_loop PRIVATE aippms::host)
