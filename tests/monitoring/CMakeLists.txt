xgdrl_add_test(monitoring_tests
  SOURCES monitoring_test.cc
  DEPS xgdrl_monitoring
  LABELS unit-concurrent)
