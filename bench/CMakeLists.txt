find_package(benchmark REQUIRED)
file(GLOB AIPPMS_BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_executable(aippms_bench ${AIPPMS_BENCH_SOURCES})
target_link_libraries(aippms_bench PRIVATE aippms_host benchmark::benchmark)
target_compile_definitions(aippms_bench PRIVATE AIPPMS_BENCH_PLUGIN_DIR="${AIPPMS_BUILD_PLUGIN_DIR}"
                                                AIPPMS_BENCH_CLI_PATH="$<TARGET_FILE:aippms>")
add_dependencies(aippms_bench aippms)
get_property(_plugin_targets GLOBAL PROPERTY AIPPMS_PLUGIN_TARGETS)
add_dependencies(aippms_bench ${_plugin_targets})
