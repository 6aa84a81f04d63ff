xgdrl_add_test(accounting_tests
  SOURCES accounting_test.cc
  DEPS xgdrl_accounting
  LABELS unit)
