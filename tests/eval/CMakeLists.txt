xgdrl_add_test(eval_metrics_tests
  SOURCES metrics_test.cc
  DEPS xgdrl_eval
  LABELS unit)

xgdrl_add_test(eval_evaluator_tests
  SOURCES evaluator_test.cc
  DEPS xgdrl_eval xgdrl_transport
  LABELS unit)
