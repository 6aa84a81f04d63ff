xgdrl_add_test(eval_metrics_tests
  SOURCES metrics_test.cc
  DEPS xgdrl_eval
  LABELS unit)

xgdrl_add_test(eval_evaluator_tests
  SOURCES evaluator_test.cc
  DEPS xgdrl_eval xgdrl_learner xgdrl_transport
  LABELS unit-concurrent)

# Spawns the real xgdrl-eval (a few short episodes).
xgdrl_add_test(eval_binary_tests
  SOURCES eval_binary_test.cc
  DEPS xgdrl_learner xgdrl_transport
  LABELS integration)
target_compile_definitions(eval_binary_tests PRIVATE
  XGDRL_EVAL_BIN="$<TARGET_FILE:xgdrl-eval>"
  XGDRL_ENSEMBLE_BIN="$<TARGET_FILE:xgdrl-ensemble-checkpoints>")
add_dependencies(eval_binary_tests xgdrl-eval xgdrl-ensemble-checkpoints)

xgdrl_add_test(eval_success_fit_tests
  SOURCES success_fit_test.cc
  DEPS xgdrl_eval xgdrl_learner xgdrl_transport
  LABELS unit-concurrent)

xgdrl_add_test(eval_checkpoint_average_tests
  SOURCES checkpoint_average_test.cc
  DEPS xgdrl_eval xgdrl_learner xgdrl_transport
  LABELS unit)

xgdrl_add_test(eval_output_tests
  SOURCES eval_output_test.cc
  DEPS xgdrl_eval
  LABELS unit)

xgdrl_add_test(eval_checkpoint_ensemble_tests
  SOURCES checkpoint_ensemble_test.cc
  DEPS xgdrl_eval xgdrl_learner xgdrl_transport
  LABELS unit)
