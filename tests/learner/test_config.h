// Test helper: a small RunConfig for learner tests (36x36 frames, the
// paper's layer stack shrunk to fit, a handful of actions).
#ifndef XGDRL_TESTS_LEARNER_TEST_CONFIG_H_
#define XGDRL_TESTS_LEARNER_TEST_CONFIG_H_

#include <string>

#include "common/check.h"
#include "proto/config.pb.h"
#include "transport/config_loader.h"

namespace xgdrl::learner::testing {

// 36 px is the smallest input the paper's conv/pool stack accepts.
inline constexpr uint32_t kFrameSize = 36;

inline std::string TestConfigText() {
  return R"pb(
    name: "learner-test"
    seed: 11
    env {
      protocol: PAPER
      frame_skip: 1
      max_frames: 100
      frame_stack: 2
      frame_size: 36
      num_actions: 2
      gas_reward_scale: 1
      lap_complete_fraction: 0.95
    }
    replay {
      capacity: 1000
      sampler: UNIFORM
      priority_exponent: 0.6
      importance_exponent: 0.4
      min_size_to_sample: 12
      samples_per_insert: 0
      compress_frames: true
      max_message_bytes: 16777216
      max_chunk_transitions: 256
      max_batch_size: 256
      max_pending_sample_requests: 8
      retry_after_ms: 5
      sndhwm: 50
      rcvhwm: 50
    }
    learner {
      gamma: 0.9
      learning_rate: 0.003
      adam_epsilon: 1e-7
      batch_size: 32
      target_update { every_steps: 25 }
      double_dqn: true
      p_target_mode: P_SUCCESS
      gamma_p: 1
      train_p: true
      weights_broadcast_period: 20
      priority_epsilon: 1e-3
      sample_timeout_ms: 300
      checkpoint_period_s: 60
      max_updates: 0
      minibatch_size: 0
      p_own_batch: true
      q_loss: "mse"
      p_loss: "bce"
      num_threads: 1
    }
    endpoints {
      replay: "tcp://127.0.0.1:1"
      weights: "tcp://127.0.0.1:*"
      learner_stats: "tcp://127.0.0.1:*"
    }
  )pb";
}

inline proto::RunConfig TestConfig() {
  auto config = transport::ParseRunConfig(TestConfigText(), "test");
  XG_CHECK(config.ok()) << config.status();
  return *config;
}

}  // namespace xgdrl::learner::testing

#endif  // XGDRL_TESTS_LEARNER_TEST_CONFIG_H_
