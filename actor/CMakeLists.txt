# xgdrl_actor: the actor's env protocol, epsilon schedule, reliable chunk
# stream, local Q/P copy and episode loop; xgdrl-actor is the thin main.
xgdrl_add_library(xgdrl_actor
  SOURCES epsilon.cc n_step.cc agent_env.cc experience_stream.cc policy.cc
          actor.cc
  DEPS xgdrl_common xgdrl_proto xgdrl_transport xgdrl_env xgdrl_nn
       xgdrl_nn_proto xgdrl_monitoring)
target_compile_options(xgdrl_actor PRIVATE -Wno-maybe-uninitialized)

xgdrl_add_binary(xgdrl-actor SOURCES main.cc DEPS xgdrl_actor)
