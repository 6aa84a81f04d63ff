xgdrl_add_test(env_track_tests
  SOURCES numpy_rng_test.cc track_test.cc track_io_test.cc
  DEPS xgdrl_env_track
  LABELS unit)

xgdrl_add_test(env_sim_tests
  SOURCES car_racing_sim_test.cc
  DEPS xgdrl_env_sim
  LABELS unit)

xgdrl_add_test(env_facade_tests
  SOURCES car_racing_env_test.cc state_backend_parity_test.cc
  DEPS xgdrl_env
  LABELS unit)

xgdrl_add_test(env_cli_tests
  SOURCES env_cli_test.cc
  DEPS xgdrl_env_cli
  LABELS unit)
