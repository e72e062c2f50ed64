# aippms_add_plugin(NAME SOURCES src...)
#   Builds one aippms plugin: a MODULE library linked against aippms::core, with hidden visibility,
#   named libaippms_<NAME>.so. In the aippms tree it lands in the build's plugin folder and installs
#   into the installed plugin folder; out of tree it lands in ${CMAKE_BINARY_DIR}/plugins (or
#   OUTPUT_DIRECTORY dir; NO_INSTALL keeps a test fixture out of the install), which is what `aippms --plugin-path` or AIPPMS_PLUGIN_PATH should point at.
function(aippms_add_plugin NAME)
  cmake_parse_arguments(ARG "NO_INSTALL" "OUTPUT_DIRECTORY" "SOURCES" ${ARGN})
  if(NOT ARG_SOURCES)
    message(FATAL_ERROR "aippms_add_plugin(${NAME}): SOURCES is required")
  endif()
  set(target aippms_plugin_${NAME})
  add_library(${target} MODULE ${ARG_SOURCES})
  target_link_libraries(${target} PRIVATE aippms::core)
  if(NOT ARG_OUTPUT_DIRECTORY)
    if(DEFINED AIPPMS_BUILD_PLUGIN_DIR)
      set(ARG_OUTPUT_DIRECTORY "${AIPPMS_BUILD_PLUGIN_DIR}")
    else()
      set(ARG_OUTPUT_DIRECTORY "${CMAKE_BINARY_DIR}/plugins")
    endif()
  endif()
  set_target_properties(${target} PROPERTIES
    OUTPUT_NAME aippms_${NAME}
    PREFIX "lib"
    CXX_STANDARD 20
    CXX_STANDARD_REQUIRED ON
    CXX_VISIBILITY_PRESET hidden
    VISIBILITY_INLINES_HIDDEN ON
    LIBRARY_OUTPUT_DIRECTORY "${ARG_OUTPUT_DIRECTORY}")
  target_compile_options(${target} PRIVATE -Wall -Wextra)
  set_property(GLOBAL APPEND PROPERTY AIPPMS_PLUGIN_TARGETS ${target})
  if(DEFINED AIPPMS_PLUGIN_INSTALL_DIR AND PROJECT_NAME STREQUAL "aippms" AND NOT ARG_NO_INSTALL)
    set_target_properties(${target} PROPERTIES INSTALL_RPATH "$ORIGIN/../..")
    install(TARGETS ${target} LIBRARY DESTINATION ${AIPPMS_PLUGIN_INSTALL_DIR})
  endif()
endfunction()
