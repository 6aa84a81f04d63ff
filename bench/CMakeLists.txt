# Benchmarks that print figures (not tests). xgdrl-bench <suite>.
xgdrl_add_binary(xgdrl-bench
  SOURCES nn_bench.cc
  DEPS xgdrl_nn xgdrl_common)
