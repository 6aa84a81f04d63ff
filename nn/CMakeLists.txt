# xgdrl_nn: the Q/P networks, losses, Adam. Eigen + common only (no protobuf,
# no zmq), so it builds, tests and benchmarks on its own.
xgdrl_add_library(xgdrl_nn
  SOURCES
    types.cc thread_pool.cc init.cc loss.cc net_config.cc network.cc
    adam.cc trainer.cc
    layers/conv2d.cc layers/max_pool2d.cc layers/dense.cc
    layers/activations.cc
  DEPS xgdrl_common Eigen3::Eigen Threads::Threads)

if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/io/CMakeLists.txt)
  add_subdirectory(io)
endif()

# GCC 12 reports false -Wmaybe-uninitialized inside its own AVX-512
# intrinsic headers when Eigen's packet code is inlined (-march=native).
target_compile_options(xgdrl_nn PRIVATE $<$<CXX_COMPILER_ID:GNU>:-Wno-maybe-uninitialized>)
