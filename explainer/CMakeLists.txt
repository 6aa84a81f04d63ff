# xgdrl_explainer: introspection and learning-based success probabilities,
# plain-language why / why-not answers, episode restore and Monte-Carlo
# ground truth, the resource ledger, the ROUTER service, the client, its
# text/JSON formats and the explanation card. xgdrl-explainer (service),
# xgdrl-explain (client) and xgdrl-explainer-bench (why latency under
# concurrent clients) are thin mains over it.
xgdrl_add_library(xgdrl_explainer
  SOURCES introspection.cc state_input.cc explanation.cc episode_restore.cc
          ground_truth.cc calibration.cc resource_ledger.cc explainer_core.cc
          episode_worker.cc episode_jobs.cc explainer_service.cc
          client.cc
          card.cc format.cc explain_cli.cc
  DEPS xgdrl_common xgdrl_proto xgdrl_transport xgdrl_monitoring xgdrl_env
       xgdrl_image xgdrl_agent xgdrl_nn xgdrl_nn_proto
  PRIVATE_DEPS opencv_core opencv_imgproc opencv_imgcodecs)
target_compile_options(xgdrl_explainer PRIVATE $<$<CXX_COMPILER_ID:GNU>:-Wno-maybe-uninitialized>)

xgdrl_add_binary(xgdrl-explainer SOURCES explainer_main.cc
  DEPS xgdrl_explainer xgdrl_eval)
xgdrl_add_binary(xgdrl-explain SOURCES explain_main.cc DEPS xgdrl_explainer)
xgdrl_add_binary(xgdrl-explainer-bench SOURCES bench_main.cc
  DEPS xgdrl_explainer xgdrl_eval)
xgdrl_add_binary(xgdrl-ground-truth-bench SOURCES ground_truth_bench_main.cc
  DEPS xgdrl_explainer xgdrl_eval)
