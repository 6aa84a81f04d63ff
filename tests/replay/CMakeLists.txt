xgdrl_add_test(replay_tests
  SOURCES sum_tree_test.cc rate_limiter_test.cc table_test.cc
          chunk_log_test.cc
  DEPS xgdrl_replay
  LABELS unit)

# Spawns the real xgdrl-replay binary and talks to it over loopback TCP.
xgdrl_add_test(replay_server_tests
  SOURCES replay_server_test.cc
  DEPS xgdrl_replay
  LABELS integration-concurrent)
target_compile_definitions(replay_server_tests PRIVATE
  XGDRL_REPLAY_BIN="$<TARGET_FILE:xgdrl-replay>")
add_dependencies(replay_server_tests xgdrl-replay)
