# xgdrl_replay: the replay table (frames, selectors, rate limiter,
# checkpoints) and its ZeroMQ service; xgdrl-replay is the thin server main,
# xgdrl-replay-bench measures insert/sample rates and bytes per transition.
xgdrl_add_library(xgdrl_replay
  SOURCES sum_tree.cc selectors.cc rate_limiter.cc frame_store.cc table.cc
          replay_service.cc chunk_log.cc
  DEPS xgdrl_common xgdrl_proto xgdrl_transport
  PRIVATE_DEPS ZLIB::ZLIB)

xgdrl_add_binary(xgdrl-replay SOURCES main.cc
  DEPS xgdrl_replay xgdrl_monitoring)
xgdrl_add_binary(xgdrl-replay-bench SOURCES bench.cc
  DEPS xgdrl_replay opencv_core opencv_imgproc opencv_imgcodecs)
