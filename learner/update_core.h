// The learner's arithmetic, without sockets: the online and target Q- and
// P-networks, their Trainers (Adam state) and one update on a decoded batch.
//
// One Step = for Q: targets from the target network (learner/targets.h),
// then nn::Trainer::Step with the items' importance weights (the TD errors
// are returned for priorities); for P (if trained): targets from P's target
// network, then P's Trainer::Step; for the success network S (if trained):
// policy-consistent success targets (the explained policy's greedy action
// at s' from the online Q, computed before the updates), optionally with
// the fraction of time left as a side input, then S's Trainer::Step. Q and
// P/S may use different items of the same decoded batch (the paper's P had
// its own minibatch).
//
// Networks are created from seeds derived from the run seed, so two cores
// built from the same config start bit-identical.
//
// Not thread-safe. The optional ThreadPool is borrowed. With P or S trained
// and a pool of >= 2 threads, the Q update and the P (then S) updates run
// concurrently, one pool thread each, with single-threaded networks: they
// are independent (own networks, items and buffers), so the result is
// bitwise that of a core without a pool. Otherwise the pool (if any) is
// shared by all networks, which run one after another.
#ifndef XGDRL_LEARNER_UPDATE_CORE_H_
#define XGDRL_LEARNER_UPDATE_CORE_H_

#include <cstdint>
#include <memory>
#include <vector>

#include "common/status.h"
#include "learner/batch_decoder.h"
#include "learner/targets.h"
#include "nn/network.h"
#include "nn/thread_pool.h"
#include "nn/trainer.h"
#include "proto/config.pb.h"

namespace xgdrl::learner {

struct CoreConfig {
  nn::NetConfig q_net;
  nn::NetConfig p_net;
  // extra_inputs: 1 the time left (time-aware), 2 the time and then the lap
  // left (BatchScalars.lap_left).
  nn::NetConfig s_net;
  nn::TrainerConfig q_trainer;
  nn::TrainerConfig p_trainer;
  nn::TrainerConfig s_trainer;
  float gamma = 0.95f;
  float gamma_p = 0.95f;
  float gamma_s = 1.0f;
  float s_policy_epsilon = 0.0f;  // the explained policy's epsilon
  bool double_dqn = false;
  PTargetMode p_mode = PTargetMode::kPaper;
  bool train_p = true;
  bool train_s = false;
  uint32_t frame_skip = 3;  // for the time-left input
  uint32_t max_frames = 1000;
  uint64_t seed = 0;  // run seed
};

// The body a NetworkChoice names, sized by env (frame_stack channels,
// frame_size pixels, num_actions), linear head.
nn::NetConfig NetConfigFor(proto::NetworkChoice choice,
                           const proto::RunConfig& config);

// Architectures from learner.{q,p}_network and success_p (sized by env),
// losses, Adam and the minibatch split from the learner section.
// InvalidArgument on an unknown loss name or a bad architecture.
StatusOr<CoreConfig> CoreConfigFromRunConfig(const proto::RunConfig& config);

class UpdateCore {
 public:
  struct Result {
    float q_loss = 0;
    float p_loss = 0;       // 0 when P is not trained
    float s_loss = 0;       // 0 when S is not trained
    float mean_abs_td = 0;  // Q's |target - prediction| over its items
  };

  static StatusOr<std::unique_ptr<UpdateCore>> Create(const CoreConfig& config,
                                                      nn::ThreadPool* pool);

  // Trains Q on items [0, q_count) and P on [p_begin, p_begin + p_count).
  // td_errors (if not null) gets Q's q_count TD errors. InvalidArgument on a
  // batch of the wrong size (checked first: the networks are then
  // unchanged) or, from nn::Trainer, on non-finite targets of a diverged
  // target network; then one of Q and P may have been updated.
  StatusOr<Result> Step(const DecodedBatch& batch, int q_count, int p_begin,
                        int p_count, std::vector<float>* td_errors);

  // Hard copy online -> target for every network.
  void CopyTargets();
  // Polyak step online -> target for every network. REQUIRES: 0 < tau <= 1.
  void SoftUpdateTargets(float tau);
  // The Adam learning rate of every trained network from the next Step.
  void SetLearningRate(double learning_rate);

  const CoreConfig& config() const { return config_; }
  bool has_p() const { return config_.train_p; }
  bool has_s() const { return config_.train_s; }
  // Whether Step runs the Q and P updates concurrently (see above).
  bool concurrent_qp() const { return qp_pool_ != nullptr; }
  nn::Network& q() { return *q_; }
  nn::Network& q_target() { return *q_target_; }
  nn::Trainer& q_trainer() { return *q_trainer_; }
  // REQUIRES: has_p().
  nn::Network& p() { return *p_; }
  nn::Network& p_target() { return *p_target_; }
  nn::Trainer& p_trainer() { return *p_trainer_; }
  // REQUIRES: has_s().
  nn::Network& s() { return *s_; }
  nn::Network& s_target() { return *s_target_; }
  nn::Trainer& s_trainer() { return *s_trainer_; }

 private:
  explicit UpdateCore(const CoreConfig& config) : config_(config) {}
  Status StepQ(const DecodedBatch& batch, int q_count, Result* result);
  Status StepP(const DecodedBatch& batch, int p_begin, int p_count,
               Result* result);
  Status StepS(const DecodedBatch& batch, int p_begin, int p_count,
               Result* result);
  // Side inputs of items [begin, begin + count) at s and s': the time left
  // (time_now_, time_next_) and, when the success network takes two, the
  // (time, lap left) pairs (side_now_, side_next_). FailedPrecondition when
  // an item has no lap_left that needs one.
  Status SideInputs(const DecodedBatch& batch, int begin, int count);
  // The success network's extras at s' and at s (null: it takes none).
  const float* SideNext() const;
  const float* SideNow() const;

  CoreConfig config_;
  nn::ThreadPool* qp_pool_ = nullptr;  // set: Q and P steps run concurrently
  std::unique_ptr<nn::Network> q_, q_target_, p_, p_target_, s_, s_target_;
  std::unique_ptr<nn::Trainer> q_trainer_, p_trainer_, s_trainer_;
  std::vector<int32_t> greedy_;
  // argmax_a Q_online(s', a) of the P/S items (the explained policy).
  std::vector<int32_t> policy_greedy_;
  bool policy_greedy_is_q_ = false;  // same items as Q's: reused by Double DQN
  std::vector<float> q_targets_;
  std::vector<float> p_targets_;
  std::vector<float> s_targets_;
  std::vector<float> time_now_, time_next_;
  std::vector<float> side_now_, side_next_;
  std::vector<float> td_;
};

}  // namespace xgdrl::learner

#endif  // XGDRL_LEARNER_UPDATE_CORE_H_
