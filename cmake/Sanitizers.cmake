# Sanitizer builds (scripts/sanitizers.sh, scripts/fuzz.sh, tests/fuzz/README.md).
#
#   -DAIPPMS_SANITIZE=address,undefined   ASan + UBSan (UBSan does not recover: the first report aborts)
#   -DAIPPMS_SANITIZE=thread              TSan
#
# The flags go on every compile and link of the tree (core, CLI, plugins, tests, fuzz targets): plugins
# are dlopen'ed, so the sanitizer runtime must be in the executable and every plugin built the same way.
# Any comma-separated list the compiler accepts works; address and thread cannot be combined.
set(AIPPMS_SANITIZE "" CACHE STRING
    "sanitizers for the whole tree: empty (none), address,undefined or thread (passed to -fsanitize=)")
set_property(CACHE AIPPMS_SANITIZE PROPERTY STRINGS "" "address,undefined" "address" "undefined" "thread")

if(AIPPMS_SANITIZE)
  string(REPLACE "," ";" _aippms_sanitizers "${AIPPMS_SANITIZE}")
  foreach(_s IN LISTS _aippms_sanitizers)
    if(NOT _s MATCHES "^(address|undefined|thread|leak|float-divide-by-zero|integer|nullability|implicit-conversion)$")
      message(FATAL_ERROR "AIPPMS_SANITIZE: unknown sanitizer '${_s}' (use address,undefined or thread)")
    endif()
  endforeach()
  if("address" IN_LIST _aippms_sanitizers AND "thread" IN_LIST _aippms_sanitizers)
    message(FATAL_ERROR "AIPPMS_SANITIZE: address and thread cannot be combined; make two builds")
  endif()
  set(_aippms_sanitize_flags -fsanitize=${AIPPMS_SANITIZE} -fno-omit-frame-pointer)
  if(NOT "thread" IN_LIST _aippms_sanitizers)
    # Every report is fatal (UBSan would otherwise print and go on, and a test would still pass).
    list(APPEND _aippms_sanitize_flags -fno-sanitize-recover=all)
  endif()
  add_compile_options(${_aippms_sanitize_flags})
  add_link_options(${_aippms_sanitize_flags})
  message(STATUS "aippms: sanitizers ${AIPPMS_SANITIZE} (${_aippms_sanitize_flags})")
endif()

# Fuzz targets (tests/fuzz, libFuzzer): AIPPMS_BUILD_FUZZ adds tests/fuzz (see its CMakeLists.txt for how
# g++ and clang++ builds get libFuzzer and coverage). Build them with `--target fuzz`.
option(AIPPMS_BUILD_FUZZ "Build the libFuzzer targets in tests/fuzz (use with AIPPMS_SANITIZE=address,undefined)" OFF)

# A reduced test binary for sanitizer builds, where compiling all of aippms_tests costs more than the
# runs are worth (scripts/sanitizers.sh): aippms_sanitizer_tests, made of the test sources matching
# AIPPMS_SANITIZER_TESTS (globs relative to tests/, e.g. "framework/*_test.cpp;solvers/*conformance*"),
# built exactly like aippms_tests (its definitions, include folders, libraries, precompiled headers and
# dependencies on the plugins and fixtures are copied from it). Not registered with ctest: run it directly.
set(AIPPMS_SANITIZER_TESTS "" CACHE STRING
    "test sources (globs relative to tests/) of the reduced test binary aippms_sanitizer_tests; empty: none")
function(aippms_add_sanitizer_tests)
  if(NOT AIPPMS_SANITIZER_TESTS OR NOT TARGET aippms_tests)
    return()
  endif()
  set(sources)
  foreach(glob IN LISTS AIPPMS_SANITIZER_TESTS)
    file(GLOB matched CONFIGURE_DEPENDS "${PROJECT_SOURCE_DIR}/tests/${glob}")
    if(NOT matched)
      message(FATAL_ERROR "AIPPMS_SANITIZER_TESTS: no test source matches tests/${glob}")
    endif()
    list(APPEND sources ${matched})
  endforeach()
  list(REMOVE_DUPLICATES sources)
  find_package(GTest REQUIRED)  # its imported targets are local to tests/; aippms_tests links them
  add_executable(aippms_sanitizer_tests ${sources})
  foreach(property COMPILE_DEFINITIONS INCLUDE_DIRECTORIES LINK_LIBRARIES PRECOMPILE_HEADERS)
    get_target_property(value aippms_tests ${property})
    if(value)
      set_property(TARGET aippms_sanitizer_tests PROPERTY ${property} "${value}")
    endif()
  endforeach()
  get_target_property(dependencies aippms_tests MANUALLY_ADDED_DEPENDENCIES)
  if(dependencies)
    add_dependencies(aippms_sanitizer_tests ${dependencies})
  endif()
  add_dependencies(aippms_sanitizer_tests aippms)  # the CLI tests run it
endfunction()
