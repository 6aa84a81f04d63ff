xgdrl_add_test(actor_tests
  SOURCES actor_parts_test.cc experience_stream_test.cc actor_test.cc
          n_step_test.cc
  DEPS xgdrl_actor xgdrl_replay xgdrl_nn_proto
  LABELS unit)
