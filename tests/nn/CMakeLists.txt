xgdrl_add_test(nn_tests
  SOURCES layers_test.cc adam_loss_test.cc network_test.cc
  DEPS xgdrl_nn
  LABELS unit-concurrent)
target_compile_options(nn_tests PRIVATE $<$<CXX_COMPILER_ID:GNU>:-Wno-maybe-uninitialized>)

xgdrl_add_test(nn_io_tests
  SOURCES io_test.cc
  DEPS xgdrl_nn_proto
  LABELS unit)
target_compile_options(nn_io_tests PRIVATE $<$<CXX_COMPILER_ID:GNU>:-Wno-maybe-uninitialized>)
