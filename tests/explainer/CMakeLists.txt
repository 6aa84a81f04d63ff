xgdrl_add_test(explainer_unit_tests
  SOURCES introspection_test.cc calibration_test.cc resource_ledger_test.cc
  DEPS xgdrl_explainer
  LABELS unit)

# In-process service on loopback TCP: weights broadcast from the test, live
# actor states, bad requests beside a good client, ground truth against a
# direct rollout count, the resource ledger.
xgdrl_add_test(explainer_service_tests
  SOURCES service_test.cc ground_truth_test.cc test_util.cc
  DEPS xgdrl_explainer
  LABELS integration-concurrent)

# Spawns the real xgdrl-explainer and xgdrl-explain binaries.
xgdrl_add_test(explainer_binary_tests
  SOURCES binary_test.cc
  DEPS xgdrl_explainer
  LABELS integration)
target_compile_definitions(explainer_binary_tests PRIVATE
  XGDRL_EXPLAINER_BIN="$<TARGET_FILE:xgdrl-explainer>"
  XGDRL_EXPLAIN_BIN="$<TARGET_FILE:xgdrl-explain>")
add_dependencies(explainer_binary_tests xgdrl-explainer xgdrl-explain)
