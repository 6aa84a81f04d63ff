# Shared build conventions for every xgdrl target.

set(XGDRL_WARNINGS -Wall -Wextra)

function(xgdrl_set_options target)
  target_compile_options(${target} PRIVATE ${XGDRL_WARNINGS})
  if(XGDRL_NATIVE)
    target_compile_options(${target} PRIVATE -march=native)
  endif()
endfunction()

# xgdrl_add_library(name SOURCES a.cc b.cc DEPS x y [PRIVATE_DEPS z])
# Includes are root-relative ("env/track.h"), so every library exposes the
# source root publicly.
function(xgdrl_add_library name)
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPS;PRIVATE_DEPS" ${ARGN})
  add_library(${name} STATIC ${ARG_SOURCES})
  target_include_directories(${name} PUBLIC ${PROJECT_SOURCE_DIR})
  target_link_libraries(${name} PUBLIC ${ARG_DEPS} PRIVATE ${ARG_PRIVATE_DEPS})
  xgdrl_set_options(${name})
endfunction()

# xgdrl_add_binary(name SOURCES main.cc DEPS lib...) -> build/bin/name
function(xgdrl_add_binary name)
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_DEPS})
  xgdrl_set_options(${name})
endfunction()

# xgdrl_add_test(name SOURCES x_test.cc DEPS lib... [LABELS l] [TIMEOUT s])
# One label per test (gtest_discover_tests splits a list): unit, integration,
# slow, and unit-concurrent / integration-concurrent for tests that run
# threads; ctest -L takes a regex, so -L unit also selects unit-concurrent
# and run_tests.sh --sanitize thread selects -L concurrent.
# One GoogleTest binary per call; each TEST becomes one ctest case.
function(xgdrl_add_test name)
  cmake_parse_arguments(ARG "" "TIMEOUT" "SOURCES;DEPS;LABELS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_DEPS} GTest::gtest GTest::gtest_main)
  xgdrl_set_options(${name})
  if(NOT ARG_TIMEOUT)
    set(ARG_TIMEOUT 120)
  endif()
  if(XGDRL_SANITIZE)
    math(EXPR ARG_TIMEOUT "${ARG_TIMEOUT} * 4")  # sanitized code runs slower
    # ... and so do the deadlines a test waits on (XGDRL_TEST_TIME_SCALE).
    target_compile_definitions(${name} PRIVATE XGDRL_TEST_TIME_SCALE=4)
  endif()
  gtest_discover_tests(${name}
    WORKING_DIRECTORY ${PROJECT_SOURCE_DIR}
    PROPERTIES TIMEOUT ${ARG_TIMEOUT} LABELS "${ARG_LABELS}"
    DISCOVERY_TIMEOUT 60)
endfunction()
