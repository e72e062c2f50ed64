# The Python package `aippms`: python/aippms/ (pure Python) and the pybind11 extension aippms._aippms
# (module.cpp, python_problem.cpp). Built into build/python/aippms/, so that PYTHONPATH=build/python
# imports it from the build tree; `cmake --install` puts it in AIPPMS_PYTHON_INSTALL_DIR under the prefix.
# NO_EXTRAS: no LTO, which would make the link the slowest step of the build for little gain here.
pybind11_add_module(aippms_python NO_EXTRAS module.cpp python_problem.cpp)
target_link_libraries(aippms_python PRIVATE aippms_host)
set_target_properties(aippms_python PROPERTIES
  OUTPUT_NAME _aippms
  LIBRARY_OUTPUT_DIRECTORY "${PROJECT_BINARY_DIR}/python/aippms")
target_precompile_headers(aippms_python PRIVATE <pybind11/pybind11.h> <fmt/format.h> <nlohmann/json.hpp>)

file(GLOB _aippms_python_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/aippms/*.py)
foreach(_file IN LISTS _aippms_python_sources)
  get_filename_component(_name "${_file}" NAME)
  configure_file("${_file}" "${PROJECT_BINARY_DIR}/python/aippms/${_name}" COPYONLY)
endforeach()

# Under the prefix, where this interpreter's own scheme puts platform packages (lib/python3.11/site-packages).
execute_process(
  COMMAND "${Python3_EXECUTABLE}" -c
          "import sysconfig; print(sysconfig.get_path('platlib', 'posix_prefix', vars={'platbase': '.', 'base': '.'}))"
  OUTPUT_VARIABLE _aippms_platlib OUTPUT_STRIP_TRAILING_WHITESPACE)
string(REGEX REPLACE "^\\./" "" _aippms_platlib "${_aippms_platlib}")
set(AIPPMS_PYTHON_INSTALL_DIR "${_aippms_platlib}" CACHE STRING
    "where `cmake --install` puts the Python package, relative to CMAKE_INSTALL_PREFIX")
# Installed under the interpreter's package folder: libaippms relative to it, so that any --prefix works.
file(RELATIVE_PATH _aippms_to_libdir "/prefix/${AIPPMS_PYTHON_INSTALL_DIR}/aippms" "/prefix/${CMAKE_INSTALL_LIBDIR}")
set_target_properties(aippms_python PROPERTIES INSTALL_RPATH "$ORIGIN/${_aippms_to_libdir}")
install(TARGETS aippms_python LIBRARY DESTINATION "${AIPPMS_PYTHON_INSTALL_DIR}/aippms")
install(FILES ${_aippms_python_sources} DESTINATION "${AIPPMS_PYTHON_INSTALL_DIR}/aippms")
