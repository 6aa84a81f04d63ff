# xgdrl_eval: the evaluator (fixed-seed episodes with the unmodified reward,
# calibration of both success probabilities against the explainer's
# Monte-Carlo rollouts), its metrics and output files; xgdrl-eval is the
# thin main.
xgdrl_add_library(xgdrl_eval
  SOURCES metrics.cc checkpoint_weights.cc evaluator.cc eval_output.cc
  DEPS xgdrl_common xgdrl_proto xgdrl_transport xgdrl_env xgdrl_agent
       xgdrl_explainer xgdrl_nn xgdrl_nn_proto)
target_compile_options(xgdrl_eval PRIVATE $<$<CXX_COMPILER_ID:GNU>:-Wno-maybe-uninitialized>)

xgdrl_add_binary(xgdrl-eval SOURCES main.cc DEPS xgdrl_eval xgdrl_transport)
