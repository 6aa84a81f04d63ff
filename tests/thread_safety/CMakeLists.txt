# Clang's -Wthread-safety over every unit that locks, and proof that it
# refuses unguarded_access.cc (orchestration/check_thread_safety.py; needs
# clang-14, which orchestration/run_tests.sh installs).
add_test(NAME ThreadSafetyAnalysis
  COMMAND python3 ${CMAKE_SOURCE_DIR}/orchestration/check_thread_safety.py
          ${CMAKE_BINARY_DIR} --jobs 2)
set_tests_properties(ThreadSafetyAnalysis PROPERTIES LABELS unit TIMEOUT 900)
