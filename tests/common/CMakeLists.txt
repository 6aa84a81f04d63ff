xgdrl_add_test(common_tests
  SOURCES status_test.cc flags_test.cc seed_test.cc resource_usage_test.cc tool_main_test.cc
          state_spec_test.cc log_sink_test.cc atomic_file_test.cc
          counter_file_test.cc status_file_test.cc
  DEPS xgdrl_common
  LABELS unit)
