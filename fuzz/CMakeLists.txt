# libFuzzer targets, one per decoder of peer or file input (issue
# "Reliability"). With XGDRL_FUZZ=ON (clang only, orchestration/fuzz.sh)
# each becomes a fuzzer binary <name>_fuzz; otherwise, with the tests, each
# becomes <name>_corpus_test, which replays fuzz/corpus/<name>/ under the
# normal compiler (and under the sanitizer pass).
set(xgdrl_fuzz_targets
    wire_envelope:xgdrl_transport
    explain_envelope:xgdrl_monitoring
    frame_codec:xgdrl_transport
    track_json:xgdrl_env_track
    config_text:xgdrl_transport
    weights_file:xgdrl_nn_proto
    learner_checkpoint:xgdrl_nn_proto
    replay_checkpoint:xgdrl_replay
    transition_chunk:xgdrl_replay
    sample_batch:xgdrl_learner)

foreach(entry ${xgdrl_fuzz_targets})
  string(REPLACE ":" ";" parts ${entry})
  list(GET parts 0 name)
  list(GET parts 1 dep)
  if(XGDRL_FUZZ)
    add_executable(${name}_fuzz ${name}_fuzz.cc)
    target_link_libraries(${name}_fuzz PRIVATE ${dep})
    target_link_options(${name}_fuzz PRIVATE -fsanitize=fuzzer)
    xgdrl_set_options(${name}_fuzz)
  elseif(XGDRL_BUILD_TESTS)
    add_executable(${name}_corpus_test ${name}_fuzz.cc corpus_test_main.cc)
    target_link_libraries(${name}_corpus_test PRIVATE ${dep} GTest::gtest
                                                      GTest::gtest_main)
    target_compile_definitions(${name}_corpus_test PRIVATE
        XGDRL_FUZZ_CORPUS="${CMAKE_CURRENT_SOURCE_DIR}/corpus/${name}")
    xgdrl_set_options(${name}_corpus_test)
    set(timeout 120)
    if(XGDRL_SANITIZE)
      set(timeout 480)
    endif()
    add_test(NAME FuzzCorpus.${name} COMMAND ${name}_corpus_test
             WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
    set_tests_properties(FuzzCorpus.${name} PROPERTIES LABELS unit
                         TIMEOUT ${timeout})
  endif()
endforeach()

# xgdrl-fuzz-seeds OUT_DIR: the seed inputs (run from the source root).
if(NOT XGDRL_FUZZ)
  xgdrl_add_binary(xgdrl-fuzz-seeds
    SOURCES make_seeds.cc
    DEPS xgdrl_replay xgdrl_monitoring xgdrl_nn_proto xgdrl_env_track
         xgdrl_transport)
endif()
