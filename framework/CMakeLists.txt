# Two libraries. libaippms (aippms::core), the SDK every plugin links: the modules core, gp, search and
# run (framework/include/aippms/<module>/, sources in src/<module>/). libaippms_host (aippms::host), what
# programs that load plugins link (registry, configuration, runner, experiments, shards, the protocol):
# plugins never link it. docs/architecture.md has the picture; tests/framework/layering_test.sh checks it.
file(GLOB AIPPMS_CORE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/core/*.cpp
     ${CMAKE_CURRENT_SOURCE_DIR}/src/gp/*.cpp ${CMAKE_CURRENT_SOURCE_DIR}/src/search/*.cpp
     ${CMAKE_CURRENT_SOURCE_DIR}/src/run/*.cpp)
add_library(aippms_core SHARED ${AIPPMS_CORE_SOURCES})
add_library(aippms::core ALIAS aippms_core)
set_target_properties(aippms_core PROPERTIES OUTPUT_NAME aippms VERSION ${PROJECT_VERSION} SOVERSION 0
                      EXPORT_NAME core)
target_include_directories(aippms_core PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<BUILD_INTERFACE:${CMAKE_CURRENT_BINARY_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_compile_features(aippms_core PUBLIC cxx_std_20)
target_link_libraries(aippms_core PUBLIC Eigen3::Eigen Boost::headers fmt::fmt Threads::Threads nlohmann_json::nlohmann_json)
# Eigen dominates compile time: one precompiled header for the core's translation units.
target_precompile_headers(aippms_core PRIVATE <Eigen/Dense> <vector> <memory> <string> <fmt/format.h>)

file(GLOB AIPPMS_HOST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/host/*.cpp)
add_library(aippms_host SHARED ${AIPPMS_HOST_SOURCES})
add_library(aippms::host ALIAS aippms_host)
set_target_properties(aippms_host PROPERTIES OUTPUT_NAME aippms_host VERSION ${PROJECT_VERSION} SOVERSION 0 INSTALL_RPATH "$ORIGIN"
                      EXPORT_NAME host)
target_link_libraries(aippms_host PUBLIC aippms_core
                                  PRIVATE Boost::filesystem tomlplusplus::tomlplusplus ${CMAKE_DL_LIBS})
target_compile_definitions(aippms_host PRIVATE
  AIPPMS_DEFAULT_PROBLEM="${AIPPMS_DEFAULT_PROBLEM}" AIPPMS_DEFAULT_SOLVER="${AIPPMS_DEFAULT_SOLVER}")
target_precompile_headers(aippms_host PRIVATE <vector> <memory> <string> <fmt/format.h> <nlohmann/json.hpp>)

configure_file(${CMAKE_CURRENT_SOURCE_DIR}/version.hpp.in ${CMAKE_CURRENT_BINARY_DIR}/include/aippms/core/version.hpp @ONLY)

file(GLOB AIPPMS_CLI_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cli/*.cpp)
add_executable(aippms ${AIPPMS_CLI_SOURCES})
target_link_libraries(aippms PRIVATE aippms_host Boost::program_options)
target_compile_definitions(aippms PRIVATE AIPPMS_DEFAULT_PROBLEM="${AIPPMS_DEFAULT_PROBLEM}"
                                          AIPPMS_DEFAULT_SOLVER="${AIPPMS_DEFAULT_SOLVER}")
set_target_properties(aippms PROPERTIES INSTALL_RPATH "$ORIGIN/../${CMAKE_INSTALL_LIBDIR}")

# Installation and the CMake package for out-of-tree plugins.
include(CMakePackageConfigHelpers)
install(TARGETS aippms_core aippms_host EXPORT aippmsTargets
        LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
        INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(TARGETS aippms RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/include/aippms ${CMAKE_CURRENT_BINARY_DIR}/include/aippms
        DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
set(AIPPMS_CMAKE_DIR ${CMAKE_INSTALL_LIBDIR}/cmake/aippms)
install(EXPORT aippmsTargets NAMESPACE aippms:: DESTINATION ${AIPPMS_CMAKE_DIR})
configure_package_config_file(${PROJECT_SOURCE_DIR}/cmake/aippmsConfig.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/aippmsConfig.cmake INSTALL_DESTINATION ${AIPPMS_CMAKE_DIR})
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/aippmsConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/aippmsConfig.cmake ${CMAKE_CURRENT_BINARY_DIR}/aippmsConfigVersion.cmake
        ${PROJECT_SOURCE_DIR}/cmake/AippmsPlugin.cmake DESTINATION ${AIPPMS_CMAKE_DIR})
