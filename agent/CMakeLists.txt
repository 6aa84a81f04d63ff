# xgdrl_agent: what actor, explainer and eval share about the agent: the env
# as the agent steps it (AgentEnv, from the config's env section) and the
# local copy of the broadcast networks (LocalPolicy). No sockets.
xgdrl_add_library(xgdrl_agent
  SOURCES agent_env.cc policy.cc
  DEPS xgdrl_common xgdrl_proto xgdrl_env xgdrl_nn xgdrl_nn_proto)
target_compile_options(xgdrl_agent PRIVATE $<$<CXX_COMPILER_ID:GNU>:-Wno-maybe-uninitialized>)
