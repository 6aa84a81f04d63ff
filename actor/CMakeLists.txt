# xgdrl_actor: the actor's epsilon schedule, n-step accumulator, reliable
# chunk stream and episode loop (the env protocol and the local Q/P copy are
# agent/'s); xgdrl-actor is the thin main.
xgdrl_add_library(xgdrl_actor
  SOURCES epsilon.cc n_step.cc experience_stream.cc actor.cc
  DEPS xgdrl_common xgdrl_proto xgdrl_transport xgdrl_env xgdrl_agent
       xgdrl_nn xgdrl_nn_proto xgdrl_monitoring)
target_compile_options(xgdrl_actor PRIVATE $<$<CXX_COMPILER_ID:GNU>:-Wno-maybe-uninitialized>)

xgdrl_add_binary(xgdrl-actor SOURCES main.cc DEPS xgdrl_actor)
