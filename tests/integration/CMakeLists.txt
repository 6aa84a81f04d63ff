# Real processes on loopback: replay, learner, actors, the cluster script.
if(TARGET xgdrl-learner AND TARGET xgdrl-actor AND TARGET xgdrl-replay)
  xgdrl_add_test(cluster_tests
    SOURCES cluster_test.cc
    DEPS xgdrl_transport xgdrl_proto
    LABELS integration
    TIMEOUT 300)
  target_compile_definitions(cluster_tests PRIVATE
    XGDRL_REPLAY_BIN="$<TARGET_FILE:xgdrl-replay>"
    XGDRL_LEARNER_BIN="$<TARGET_FILE:xgdrl-learner>"
    XGDRL_ACTOR_BIN="$<TARGET_FILE:xgdrl-actor>")
  add_dependencies(cluster_tests xgdrl-replay xgdrl-learner xgdrl-actor
                   xgdrl-accounting)
endif()

# "It learns" (label slow, ~2 min): random vs a 90 s smoke training run.
if(TARGET xgdrl-learner AND TARGET xgdrl-actor AND TARGET xgdrl-replay)
  xgdrl_add_test(learning_tests
    SOURCES learning_test.cc
    DEPS xgdrl_common
    LABELS slow
    TIMEOUT 600)
  target_compile_definitions(learning_tests PRIVATE
    XGDRL_ACTOR_BIN="$<TARGET_FILE:xgdrl-actor>")
  add_dependencies(learning_tests xgdrl-replay xgdrl-learner xgdrl-actor)
endif()

# run_local_cluster.sh with the explainer: why --actor and resources.csv;
# with --secure, every server refusing peers without the client key.
if(TARGET xgdrl-learner AND TARGET xgdrl-actor AND TARGET xgdrl-replay AND
   TARGET xgdrl-explainer AND TARGET xgdrl-explain)
  xgdrl_add_test(explainer_cluster_tests
    SOURCES explainer_cluster_test.cc
    DEPS xgdrl_common xgdrl_transport xgdrl_monitoring
    LABELS integration
    TIMEOUT 300)
  target_compile_definitions(explainer_cluster_tests PRIVATE
    XGDRL_EXPLAIN_BIN="$<TARGET_FILE:xgdrl-explain>")
  add_dependencies(explainer_cluster_tests xgdrl-replay xgdrl-learner
                   xgdrl-actor xgdrl-explainer xgdrl-explain xgdrl-accounting
                   xgdrl-keygen)
endif()

# Two network namespaces joined by a veth pair: servers in one, actors in
# the other, over CURVE; a stop by SIGTERM and one by --duration, each
# losing no transition (label netns; skipped without root).
if(TARGET xgdrl-learner AND TARGET xgdrl-actor AND TARGET xgdrl-replay AND
   TARGET xgdrl-explainer AND TARGET xgdrl-keygen AND TARGET xgdrl-accounting)
  add_test(NAME NetnsClusterTest
    COMMAND bash ${PROJECT_SOURCE_DIR}/tests/integration/netns_cluster_test.sh
            ${CMAKE_BINARY_DIR}
    WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  set_tests_properties(NetnsClusterTest PROPERTIES
    LABELS "integration;netns" TIMEOUT 300 SKIP_RETURN_CODE 77)
endif()

# The Slurm launcher (orchestration/slurm/) on a Slurm of two slurmd that
# the test brings up on this machine: a heterogeneous job, the explainer
# asked from outside it, scancel with checkpoints, a resubmission resuming
# and ending by its --duration, the plain fallback, the batch shell's own
# stop; no transition lost at the last three. Label slurm only: the normal
# pass (run_tests.sh, ctest without -L) runs it, the sanitized passes
# (-L 'unit|integration', -L concurrent) leave it out. Skipped (77) without
# root or without slurm-wlm and munge. Its own budget is 200 s, plus up to
# about 90 s of Slurm teardown, inside the TIMEOUT.
if(TARGET xgdrl-learner AND TARGET xgdrl-actor AND TARGET xgdrl-replay AND
   TARGET xgdrl-explainer AND TARGET xgdrl-explain AND TARGET xgdrl-keygen AND
   TARGET xgdrl-accounting)
  add_test(NAME SlurmClusterTest
    COMMAND bash ${PROJECT_SOURCE_DIR}/tests/integration/slurm_cluster_test.sh
            ${CMAKE_BINARY_DIR}
    WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  set_tests_properties(SlurmClusterTest PROPERTIES
    LABELS "slurm" TIMEOUT 360 SKIP_RETURN_CODE 77)
endif()
