cmake_minimum_required(VERSION 3.22)
project(aippms VERSION 0.6.5 LANGUAGES CXX)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_CXX_VISIBILITY_PRESET hidden)
set(CMAKE_VISIBILITY_INLINES_HIDDEN ON)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM)
  set(CMAKE_CXX_COMPILER_LAUNCHER "${CCACHE_PROGRAM}")
endif()

# The main job: what `aippms run` runs with no --problem / --solver (the paper's rover with MCTS-DPW).
set(AIPPMS_DEFAULT_PROBLEM rover CACHE STRING "problem plugin of `aippms run` without --problem")
set(AIPPMS_DEFAULT_SOLVER mcts_dpw CACHE STRING "solver plugin of `aippms run` without --solver")

option(AIPPMS_BUILD_TESTS "Build the GoogleTest suite" ON)
option(AIPPMS_BUILD_BENCH "Build the Google Benchmark programs" ON)

include(GNUInstallDirs)
# Plugins live in one folder so the registry finds them next to the build or install.
set(AIPPMS_PLUGIN_INSTALL_DIR "${CMAKE_INSTALL_LIBDIR}/aippms/plugins")
set(AIPPMS_BUILD_PLUGIN_DIR "${PROJECT_BINARY_DIR}/plugins")
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY "${PROJECT_BINARY_DIR}/bin")
set(CMAKE_LIBRARY_OUTPUT_DIRECTORY "${PROJECT_BINARY_DIR}/lib")

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(Boost 1.74 REQUIRED COMPONENTS program_options filesystem)
find_package(fmt REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(tomlplusplus 3 REQUIRED)
find_package(Threads REQUIRED)

add_compile_options(-Wall -Wextra)
# AIPPMS_SANITIZE (address,undefined | thread) and AIPPMS_BUILD_FUZZ: flags for the whole tree, set
# before any target (see cmake/Sanitizers.cmake, scripts/sanitizers.sh, scripts/fuzz.sh).
include(cmake/Sanitizers.cmake)

add_subdirectory(framework)
include(cmake/AippmsPlugin.cmake)

file(GLOB _plugin_dirs LIST_DIRECTORIES true CONFIGURE_DEPENDS
     ${PROJECT_SOURCE_DIR}/plugins/* ${PROJECT_SOURCE_DIR}/problems/* ${PROJECT_SOURCE_DIR}/solvers/*)
foreach(_dir IN LISTS _plugin_dirs)
  if(EXISTS "${_dir}/CMakeLists.txt")
    add_subdirectory("${_dir}")
  endif()
endforeach()

add_subdirectory(tools)

# What the main job needs and nothing else (scripts/bootstrap.sh builds it): the CLI and every plugin, not
# the test binary, the benchmarks, the tools or the fuzzers.
add_custom_target(aippms_runtime)
get_property(_runtime_plugins GLOBAL PROPERTY AIPPMS_PLUGIN_TARGETS)
add_dependencies(aippms_runtime aippms ${_runtime_plugins})

# The Python package (python/, docs/python.md): on when Python 3's headers and pybind11 are found. Debian's
# interpreter by default (its numpy, pandas, pytest), not whichever python3 comes first in PATH; choose
# another with -DPython3_EXECUTABLE=/path/to/python3.
if(NOT DEFINED Python3_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python3_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "the interpreter the Python package is built for")
endif()
find_package(Python3 COMPONENTS Interpreter Development.Module)
if(Python3_FOUND)
  find_package(pybind11 CONFIG QUIET)
endif()
if(Python3_FOUND AND pybind11_FOUND)
  option(AIPPMS_PYTHON "Build the Python package (python/)" ON)
else()
  option(AIPPMS_PYTHON "Build the Python package (python/)" OFF)
endif()
if(AIPPMS_PYTHON)
  if(NOT (Python3_FOUND AND pybind11_FOUND))
    message(FATAL_ERROR "AIPPMS_PYTHON needs Python 3 headers and pybind11 (Debian: python3-dev pybind11-dev)")
  endif()
  message(STATUS "aippms: Python package for ${Python3_EXECUTABLE} (${Python3_VERSION}), pybind11 ${pybind11_VERSION}")
  add_subdirectory(python)
  # `import aippms` works after the README's first command.
  add_dependencies(aippms_runtime aippms_python)
else()
  message(STATUS "aippms: Python package skipped (AIPPMS_PYTHON off, or no Python 3 headers / pybind11: "
                 "Debian's python3-dev pybind11-dev)")
endif()

if(AIPPMS_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
# Sanitizer and fuzz builds (cmake/Sanitizers.cmake): the reduced test binary, the libFuzzer targets.
if(AIPPMS_BUILD_TESTS)
  aippms_add_sanitizer_tests()
endif()
if(AIPPMS_BUILD_FUZZ)
  add_subdirectory(tests/fuzz)
endif()
if(AIPPMS_BUILD_BENCH AND EXISTS "${PROJECT_SOURCE_DIR}/bench/CMakeLists.txt")
  add_subdirectory(bench)
endif()
