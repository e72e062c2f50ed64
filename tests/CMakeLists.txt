find_package(GTest REQUIRED)
include(GoogleTest)

# One test binary for the whole suite (links once); test files mirror the source tree.
file(GLOB_RECURSE AIPPMS_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
add_executable(aippms_tests ${AIPPMS_TEST_SOURCES})
# The .pomdp reader is tested on hand-written text directly, not only through its plugin.
target_sources(aippms_tests PRIVATE ${PROJECT_SOURCE_DIR}/problems/pomdp_file/pomdp_model.cpp)
target_link_libraries(aippms_tests PRIVATE aippms_host GTest::gtest GTest::gtest_main nlohmann_json::nlohmann_json)
target_include_directories(aippms_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(aippms_tests PRIVATE
  AIPPMS_TEST_PLUGIN_DIR="${AIPPMS_BUILD_PLUGIN_DIR}"
  AIPPMS_TEST_FIXTURE_DIR="${CMAKE_CURRENT_BINARY_DIR}/fixtures"
  AIPPMS_CLI_PATH="$<TARGET_FILE:aippms>"
  AIPPMS_ROVER_EXACT_PATH="$<TARGET_FILE:rover_exact>"
  AIPPMS_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  AIPPMS_BINARY_DIR="${PROJECT_BINARY_DIR}")
target_precompile_headers(aippms_tests PRIVATE <gtest/gtest.h> <Eigen/Dense> <vector> <string>)
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/fixtures/CMakeLists.txt)
  add_subdirectory(fixtures)
endif()
get_property(_plugin_targets GLOBAL PROPERTY AIPPMS_PLUGIN_TARGETS)
if(_plugin_targets)
  add_dependencies(aippms_tests ${_plugin_targets})
endif()
add_dependencies(aippms_tests aippms rover_exact)
gtest_discover_tests(aippms_tests DISCOVERY_MODE PRE_TEST WORKING_DIRECTORY ${PROJECT_BINARY_DIR})

# The CMake package is tested the way a plugin author uses it.
add_test(NAME sdk.out_of_tree_plugin
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/sdk/out_of_tree_plugin.sh ${PROJECT_BINARY_DIR} ${PROJECT_SOURCE_DIR})
set_tests_properties(sdk.out_of_tree_plugin PROPERTIES TIMEOUT 600)

# A loop outside aippms (examples/external_loop) plays `aippms serve` against `aippms world` and writes the
# trials of `aippms run`, trial for trial.
foreach(_case IN ITEMS
    "rover|--problem;rover;--belief;gp;--solver;mcts_dpw"
    "isrs|--problem;isrs;--solver;pomcp;--set;tree_queries=200"
    "survey|--problem;survey"
    "tiger|--problem;tiger;--belief;particles;--solver;pomcp")
  string(REPLACE "|" ";" _parts "${_case}")
  list(POP_FRONT _parts _name)
  add_test(NAME examples.external_loop.${_name}
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/examples/external_loop_test.sh $<TARGET_FILE:aippms> ${PROJECT_SOURCE_DIR}
                   3 5 ${_parts})
  set_tests_properties(examples.external_loop.${_name} PROPERTIES TIMEOUT 300)
endforeach()

# The Python package (python/, docs/python.md): its pytest suite, a ctest entry per file, and the examples
# of examples/python, all against the build tree's package.
if(TARGET aippms_python)
  set(_python_environment "PYTHONPATH=${PROJECT_BINARY_DIR}/python" "AIPPMS_CLI=$<TARGET_FILE:aippms>" "MPLBACKEND=Agg")
  file(GLOB _python_tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/python/test_*.py)
  foreach(_file IN LISTS _python_tests)
    get_filename_component(_name "${_file}" NAME_WE)
    add_test(NAME python.${_name} COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/python/run_pytest.py ${_file})
    set_tests_properties(python.${_name} PROPERTIES ENVIRONMENT "${_python_environment}" SKIP_RETURN_CODE 77
                         TIMEOUT 300)
  endforeach()
  foreach(_example IN ITEMS tiger rocksample walkthrough)
    add_test(NAME examples.python.${_example}
             COMMAND ${Python3_EXECUTABLE} ${PROJECT_SOURCE_DIR}/examples/python/${_example}.py
             WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
    set_tests_properties(examples.python.${_example} PROPERTIES ENVIRONMENT "${_python_environment}" TIMEOUT 300)
  endforeach()
endif()

# `aippms view` reports in headless Chromium (skipped, exit 77, where chromium is not installed).
add_test(NAME cli.view_in_browser
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli/view/browser_test.sh $<TARGET_FILE:aippms> ${PROJECT_SOURCE_DIR} ${PROJECT_BINARY_DIR})
set_tests_properties(cli.view_in_browser PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 600)

# The modules' layering: core <- gp <- search <- run <- host, and plugins on the SDK only.
add_test(NAME framework.layering
         COMMAND python3 ${CMAKE_CURRENT_SOURCE_DIR}/framework/layering_test.py ${PROJECT_SOURCE_DIR} ${AIPPMS_BUILD_PLUGIN_DIR})
