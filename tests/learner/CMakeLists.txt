xgdrl_add_test(learner_tests
  SOURCES targets_test.cc batch_decoder_test.cc update_core_test.cc
          metrics_test.cc stats_server_test.cc replay_client_test.cc
          schedule_test.cc
  DEPS xgdrl_learner
  LABELS unit-concurrent)

# Spawns the real xgdrl-replay and xgdrl-learner and talks to them over
# loopback TCP.
xgdrl_add_test(learner_process_tests
  SOURCES learner_process_test.cc
  DEPS xgdrl_learner
  LABELS integration-concurrent
  TIMEOUT 180)
target_compile_definitions(learner_process_tests PRIVATE
  XGDRL_REPLAY_BIN="$<TARGET_FILE:xgdrl-replay>"
  XGDRL_LEARNER_BIN="$<TARGET_FILE:xgdrl-learner>")
add_dependencies(learner_process_tests xgdrl-replay xgdrl-learner)
