# xgdrl_eval: the evaluator (fixed-seed episodes with the unmodified reward,
# calibration of both success probabilities against the explainer's
# Monte-Carlo rollouts), its metrics and output files, and the refit of a
# success network on Monte-Carlo labels, the average and the Q ensemble of
# checkpoints; xgdrl-eval, xgdrl-fit-success, xgdrl-average-checkpoints and
# xgdrl-ensemble-checkpoints are the thin mains.
xgdrl_add_library(xgdrl_eval
  SOURCES metrics.cc checkpoint_weights.cc evaluator.cc eval_output.cc
          success_fit.cc checkpoint_average.cc checkpoint_ensemble.cc
  DEPS xgdrl_common xgdrl_proto xgdrl_transport xgdrl_env xgdrl_agent
       xgdrl_explainer xgdrl_nn xgdrl_nn_proto)
target_compile_options(xgdrl_eval PRIVATE $<$<CXX_COMPILER_ID:GNU>:-Wno-maybe-uninitialized>)

xgdrl_add_binary(xgdrl-eval SOURCES main.cc DEPS xgdrl_eval xgdrl_transport)
xgdrl_add_binary(xgdrl-fit-success SOURCES fit_success_main.cc
  DEPS xgdrl_eval xgdrl_transport)
xgdrl_add_binary(xgdrl-average-checkpoints SOURCES average_checkpoints_main.cc
  DEPS xgdrl_eval)
xgdrl_add_binary(xgdrl-ensemble-checkpoints SOURCES ensemble_checkpoints_main.cc
  DEPS xgdrl_eval)
