# xgdrl_learner: targets, batch decoding, the update core, replay client,
# stats ROUTER, weights PUB, metrics and checkpoints; xgdrl-learner is the
# thin main, xgdrl-learner-bench measures updates/s without sockets.
xgdrl_add_library(xgdrl_learner
  SOURCES targets.cc batch_decoder.cc async_decoder.cc update_core.cc checkpoint.cc
          replay_client.cc stats_server.cc weights_publisher.cc metrics.cc
          learner.cc schedule.cc
  DEPS xgdrl_common xgdrl_proto xgdrl_transport xgdrl_nn xgdrl_nn_proto)
target_compile_options(xgdrl_learner PRIVATE $<$<CXX_COMPILER_ID:GNU>:-Wno-maybe-uninitialized>)

xgdrl_add_binary(xgdrl-learner SOURCES main.cc
  DEPS xgdrl_learner xgdrl_monitoring)
xgdrl_add_binary(xgdrl-learner-bench SOURCES bench.cc DEPS xgdrl_learner)
