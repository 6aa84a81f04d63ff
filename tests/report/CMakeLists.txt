# orchestration/report.sh on the small recorded run directories under
# data/ (two short smoke-preset runs, one with xgdrl-eval output): every
# figure and the summary must be produced, with the paper's numbers beside
# ours. Needs python3 with numpy and matplotlib (install_deps.sh).
add_test(NAME report_generation
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/check_report.sh
          ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/report_out)
set_tests_properties(report_generation PROPERTIES LABELS unit TIMEOUT 120)

# orchestration/report/lap_baseline.py on synthetic calibration pairs.
add_test(NAME lap_baseline_report
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/check_lap_baseline.sh
          ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/lap_baseline_out)
set_tests_properties(lap_baseline_report PROPERTIES LABELS unit TIMEOUT 60)

# orchestration/report/missed_tiles.py on real tracks from xgdrl-env.
add_test(NAME missed_tiles_report
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/check_missed_tiles.sh
          ${PROJECT_SOURCE_DIR} $<TARGET_FILE:xgdrl-env>
          ${CMAKE_CURRENT_BINARY_DIR}/missed_tiles_out)
set_tests_properties(missed_tiles_report PROPERTIES LABELS unit TIMEOUT 60)

# orchestration/report/checkpoint_selection.py with a stand-in xgdrl-eval.
add_test(NAME checkpoint_selection_report
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/check_checkpoint_selection.sh
          ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/checkpoint_selection_out)
set_tests_properties(checkpoint_selection_report PROPERTIES LABELS unit TIMEOUT 60)

# orchestration/validate_checkpoint.sh keeping a Q ensemble of the best
# (validation.ensemble_size), with stand-in tools.
add_test(NAME validation_ensemble
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/check_validation_ensemble.sh
          ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/validation_ensemble_out)
set_tests_properties(validation_ensemble PROPERTIES LABELS unit TIMEOUT 60)
