file(GLOB AIPPMS_CORE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(aippms_core SHARED ${AIPPMS_CORE_SOURCES})
add_library(aippms::core ALIAS aippms_core)
set_target_properties(aippms_core PROPERTIES OUTPUT_NAME aippms VERSION ${PROJECT_VERSION} SOVERSION 0
                      EXPORT_NAME core)
target_include_directories(aippms_core PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<BUILD_INTERFACE:${CMAKE_CURRENT_BINARY_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_compile_features(aippms_core PUBLIC cxx_std_20)
target_link_libraries(aippms_core
  PUBLIC Eigen3::Eigen Boost::headers fmt::fmt Threads::Threads nlohmann_json::nlohmann_json
  PRIVATE Boost::filesystem tomlplusplus::tomlplusplus ${CMAKE_DL_LIBS})
target_compile_definitions(aippms_core PRIVATE AIPPMS_BUILDING_CORE
  AIPPMS_DEFAULT_PROBLEM="${AIPPMS_DEFAULT_PROBLEM}" AIPPMS_DEFAULT_SOLVER="${AIPPMS_DEFAULT_SOLVER}"
  AIPPMS_BUILD_PLUGIN_DIR="${AIPPMS_BUILD_PLUGIN_DIR}"
  AIPPMS_INSTALL_PLUGIN_DIR="${CMAKE_INSTALL_PREFIX}/${AIPPMS_PLUGIN_INSTALL_DIR}")
# Eigen dominates compile time: one precompiled header for the core's translation units.
target_precompile_headers(aippms_core PRIVATE <Eigen/Dense> <vector> <memory> <string> <fmt/format.h>)

configure_file(${CMAKE_CURRENT_SOURCE_DIR}/version.hpp.in ${CMAKE_CURRENT_BINARY_DIR}/include/aippms/version.hpp @ONLY)

file(GLOB AIPPMS_CLI_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cli/*.cpp)
add_executable(aippms ${AIPPMS_CLI_SOURCES})
target_link_libraries(aippms PRIVATE aippms_core Boost::program_options nlohmann_json::nlohmann_json)
target_compile_definitions(aippms PRIVATE AIPPMS_DEFAULT_PROBLEM="${AIPPMS_DEFAULT_PROBLEM}"
                                          AIPPMS_DEFAULT_SOLVER="${AIPPMS_DEFAULT_SOLVER}")
set_target_properties(aippms PROPERTIES INSTALL_RPATH "$ORIGIN/../${CMAKE_INSTALL_LIBDIR}")

# Installation and the CMake package for out-of-tree plugins.
include(CMakePackageConfigHelpers)
install(TARGETS aippms_core EXPORT aippmsTargets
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
