# Analysis programs built on the framework (one folder each), beside the aippms CLI in bin/.
file(GLOB _tool_dirs LIST_DIRECTORIES true CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*)
foreach(_dir IN LISTS _tool_dirs)
  if(EXISTS "${_dir}/CMakeLists.txt")
    add_subdirectory("${_dir}")
  endif()
endforeach()
