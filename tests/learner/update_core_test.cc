#include "learner/update_core.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <string>
#include <tuple>
#include <vector>

#include "learner/checkpoint.h"
#include "tests/learner/test_config.h"

namespace xgdrl::learner {
namespace {

// A deterministic decoded batch of n items.
DecodedBatch SyntheticBatch(const UpdateCore& core, int n) {
  DecodedBatch b;
  b.scalars.Resize(n);
  const int64_t in = core.config().q_net.input_size();
  b.states.resize(n * in);
  b.next_states.resize(n * in);
  for (int64_t i = 0; i < n * in; ++i) {
    b.states[i] = static_cast<uint8_t>((i * 37) % 255);
    b.next_states[i] = static_cast<uint8_t>((i * 53) % 255);
  }
  for (int i = 0; i < n; ++i) {
    b.scalars.keys[i] = i;
    b.scalars.actions[i] = i % core.config().q_net.num_actions;
    b.scalars.rewards[i] = 0.1f * (i % 5);
    b.scalars.terminal[i] = i % 7 == 0;
    b.scalars.truncated[i] = i % 11 == 0;
    b.scalars.lap_finished[i] = i % 13 == 0;
    b.scalars.importance_weights[i] = 1.0f;
  }
  return b;
}

std::unique_ptr<UpdateCore> MakeCore(nn::ThreadPool* pool = nullptr) {
  auto config = CoreConfigFromRunConfig(testing::TestConfig());
  EXPECT_TRUE(config.ok()) << config.status();
  auto core = UpdateCore::Create(*config, pool);
  EXPECT_TRUE(core.ok()) << core.status();
  return std::move(core).value();
}

std::vector<float> Params(nn::Network& net) {
  auto p = net.flat_params();
  return std::vector<float>(p.data(), p.data() + p.size());
}

TEST(UpdateCoreTest, StepsTrainBothNetworksAndReportTd) {
  auto core = MakeCore();
  const DecodedBatch batch = SyntheticBatch(*core, 64);
  const auto q0 = Params(core->q());
  const auto p0 = Params(core->p());
  std::vector<float> td;
  auto r = core->Step(batch, 32, 32, 32, &td);
  ASSERT_TRUE(r.ok()) << r.status();
  EXPECT_EQ(td.size(), 32u);
  EXPECT_GT(r->q_loss, 0);
  EXPECT_GT(r->p_loss, 0);
  EXPECT_NE(Params(core->q()), q0);
  EXPECT_NE(Params(core->p()), p0);
  // Targets stay until copied.
  EXPECT_EQ(Params(core->q_target()), q0);
  core->CopyTargets();
  EXPECT_EQ(Params(core->q_target()), Params(core->q()));
  EXPECT_EQ(Params(core->p_target()), Params(core->p()));
  EXPECT_EQ(core->Step(batch, 32, 40, 32, &td).status().code(),
            StatusCode::kInvalidArgument);
}

// Adam's first step is proportional to the learning rate, so a core set to
// half the rate moves every parameter of Q and P half as far.
TEST(UpdateCoreTest, SetLearningRateScalesTheStepOfEveryNetwork) {
  auto full = MakeCore();
  auto half = MakeCore();
  half->SetLearningRate(0.5 * full->q_trainer().adam().config().learning_rate);
  const auto q0 = Params(full->q());
  const auto p0 = Params(full->p());
  ASSERT_EQ(Params(half->q()), q0);
  const DecodedBatch batch = SyntheticBatch(*full, 64);
  std::vector<float> td;
  ASSERT_TRUE(full->Step(batch, 32, 32, 32, &td).ok());
  ASSERT_TRUE(half->Step(batch, 32, 32, 32, &td).ok());
  for (auto [net0, a, b] :
       {std::tuple{&q0, Params(full->q()), Params(half->q())},
        std::tuple{&p0, Params(full->p()), Params(half->p())}}) {
    double moved = 0;
    for (size_t i = 0; i < net0->size(); ++i) {
      const double d_full = a[i] - (*net0)[i];
      const double d_half = b[i] - (*net0)[i];
      EXPECT_NEAR(d_half, 0.5 * d_full, 1e-6) << i;
      moved += std::fabs(d_full);
    }
    EXPECT_GT(moved, 0);
  }
}

// With a pool, Q and P update concurrently; the result is bitwise that of
// the single-threaded core, for any pool width.
TEST(UpdateCoreTest, ConcurrentQAndPStepsEqualTheSequentialOnes) {
  for (int threads : {2, 3}) {
    nn::ThreadPool pool(threads);
    auto sequential = MakeCore();
    auto concurrent = MakeCore(&pool);
    ASSERT_TRUE(concurrent->concurrent_qp());
    ASSERT_FALSE(sequential->concurrent_qp());
    const DecodedBatch batch = SyntheticBatch(*sequential, 64);
    for (int i = 0; i < 3; ++i) {
      std::vector<float> td_a, td_b;
      auto a = sequential->Step(batch, 32, 32, 32, &td_a);
      auto b = concurrent->Step(batch, 32, 32, 32, &td_b);
      ASSERT_TRUE(a.ok()) << a.status();
      ASSERT_TRUE(b.ok()) << b.status();
      EXPECT_EQ(a->q_loss, b->q_loss);
      EXPECT_EQ(a->p_loss, b->p_loss);
      EXPECT_EQ(a->mean_abs_td, b->mean_abs_td);
      EXPECT_EQ(td_a, td_b);
    }
    EXPECT_EQ(Params(sequential->q()), Params(concurrent->q()));
    EXPECT_EQ(Params(sequential->p()), Params(concurrent->p()));
    EXPECT_EQ(concurrent->Step(batch, 32, 40, 32, nullptr).status().code(),
              StatusCode::kInvalidArgument);
  }
}

std::unique_ptr<UpdateCore> MakeSuccessCore(
    nn::ThreadPool* pool = nullptr, proto::LearnerConfig::PTargetMode p_mode =
                                        proto::LearnerConfig::P_SUCCESS) {
  proto::RunConfig run = testing::TestConfig();
  run.mutable_learner()->set_p_target_mode(p_mode);
  run.mutable_learner()->mutable_success_p()->set_train(true);
  run.mutable_learner()->mutable_success_p()->set_time_input(true);
  run.mutable_learner()->mutable_success_p()->set_gamma(1.0);
  run.mutable_learner()->set_dueling(true);
  auto config = CoreConfigFromRunConfig(run);
  EXPECT_TRUE(config.ok()) << config.status();
  EXPECT_EQ(config->s_net.extra_inputs, 1);
  auto core = UpdateCore::Create(*config, pool);
  EXPECT_TRUE(core.ok()) << core.status();
  return std::move(core).value();
}

// The solve preset's arrangement: a paper-mode P and S on Q's items (the
// policy's greedy actions at s' reused as Double DQN's); the concurrent
// core equals the sequential one bitwise.
TEST(UpdateCoreTest,
     PaperPAndSuccessNetworkOnQsItemsConcurrentlyAsSequentially) {
  for (int threads : {2, 3}) {
    nn::ThreadPool pool(threads);
    auto sequential = MakeSuccessCore(nullptr, proto::LearnerConfig::P_PAPER);
    auto concurrent = MakeSuccessCore(&pool, proto::LearnerConfig::P_PAPER);
    ASSERT_TRUE(concurrent->concurrent_qp());
    DecodedBatch batch = SyntheticBatch(*sequential, 32);
    for (int i = 0; i < 32; ++i) batch.scalars.steps[i] = 10 * i;
    const auto s0 = Params(sequential->s());
    for (int i = 0; i < 3; ++i) {
      std::vector<float> td_a, td_b;
      auto a = sequential->Step(batch, 32, 0, 32, &td_a);
      auto b = concurrent->Step(batch, 32, 0, 32, &td_b);
      ASSERT_TRUE(a.ok() && b.ok()) << a.status() << b.status();
      EXPECT_EQ(a->q_loss, b->q_loss);
      EXPECT_EQ(a->p_loss, b->p_loss);
      EXPECT_EQ(a->s_loss, b->s_loss);
      EXPECT_EQ(td_a, td_b);
    }
    EXPECT_NE(Params(sequential->s()), s0);
    EXPECT_EQ(Params(sequential->q()), Params(concurrent->q()));
    EXPECT_EQ(Params(sequential->p()), Params(concurrent->p()));
    EXPECT_EQ(Params(sequential->s()), Params(concurrent->s()));
  }
}

// The success network trains beside Q and P (multi-step items, time-left
// input), concurrently bitwise as sequentially, and survives a checkpoint.
TEST(UpdateCoreTest, SuccessNetworkTrainsConcurrentlyAndCheckpoints) {
  nn::ThreadPool pool(2);
  auto sequential = MakeSuccessCore();
  auto concurrent = MakeSuccessCore(&pool);
  ASSERT_TRUE(sequential->has_s() && concurrent->concurrent_qp());
  DecodedBatch batch = SyntheticBatch(*sequential, 64);
  for (int i = 0; i < 64; ++i) {
    batch.scalars.steps[i] = 10 * i;
    batch.scalars.bootstrap_steps[i] = 1 + i % 3;
  }
  const auto s0 = Params(sequential->s());
  for (int i = 0; i < 2; ++i) {
    auto a = sequential->Step(batch, 32, 32, 32, nullptr);
    auto b = concurrent->Step(batch, 32, 32, 32, nullptr);
    ASSERT_TRUE(a.ok() && b.ok()) << a.status() << b.status();
    EXPECT_GT(a->s_loss, 0);
    EXPECT_EQ(a->s_loss, b->s_loss);
    EXPECT_EQ(a->q_loss, b->q_loss);
  }
  EXPECT_NE(Params(sequential->s()), s0);
  EXPECT_EQ(Params(sequential->s()), Params(concurrent->s()));
  sequential->SoftUpdateTargets(0.5f);
  EXPECT_NE(Params(sequential->s_target()), s0);

  const std::string path = ::testing::TempDir() + "/update_core_s_" +
                           std::to_string(::getpid()) + ".ckpt";
  ASSERT_TRUE(SaveLearnerCheckpoint(path, {}, sequential.get()).ok());
  auto restored = MakeSuccessCore();
  ASSERT_TRUE(LoadLearnerCheckpoint(path, restored.get()).ok());
  EXPECT_EQ(Params(restored->s()), Params(sequential->s()));
  EXPECT_EQ(Params(restored->s_target()), Params(sequential->s_target()));
  // A learner without the success network refuses the file.
  auto plain = MakeCore();
  EXPECT_EQ(LoadLearnerCheckpoint(path, plain.get()).status().code(),
            StatusCode::kFailedPrecondition);
  std::remove(path.c_str());
}

std::unique_ptr<UpdateCore> MakeLapAwareCore(bool to_head = false) {
  proto::RunConfig run = testing::TestConfig();
  proto::SuccessPConfig* sp = run.mutable_learner()->mutable_success_p();
  sp->set_train(true);
  sp->set_time_input(true);
  sp->set_lap_input(true);
  sp->set_side_inputs_to_head(to_head);
  sp->set_gamma(1.0);
  auto config = CoreConfigFromRunConfig(run);
  EXPECT_TRUE(config.ok()) << config.status();
  EXPECT_EQ(config->s_net.extra_inputs, 2);  // the time left, the lap left
  EXPECT_EQ(config->s_net.extras_to_head, to_head);
  auto core = UpdateCore::Create(*config, nullptr);
  EXPECT_TRUE(core.ok()) << core.status();
  return std::move(core).value();
}

// With lap_input the success network takes the lap left at s (and its
// target the lap left at s'); items without it are refused before any
// network moves.
class LapLeftTest : public ::testing::TestWithParam<bool> {};

TEST_P(LapLeftTest, TheLapLeftIsTheSuccessNetworksSecondInput) {
  auto a = MakeLapAwareCore(GetParam());
  auto b = MakeLapAwareCore(GetParam());
  DecodedBatch batch = SyntheticBatch(*a, 32);
  for (int i = 0; i < 32; ++i) batch.scalars.steps[i] = 10 * i;

  const auto q0 = Params(a->q());
  const auto s0 = Params(a->s());
  batch.scalars.lap_left[5] = 0.5f;  // one item lacks next_lap_left
  auto refused = a->Step(batch, 32, 0, 32, nullptr);
  EXPECT_EQ(refused.status().code(), StatusCode::kFailedPrecondition);
  EXPECT_EQ(Params(a->q()), q0);
  EXPECT_EQ(Params(a->s()), s0);

  DecodedBatch other = batch;
  for (int i = 0; i < 32; ++i) {
    batch.scalars.lap_left[i] = 0.9f - 0.02f * i;
    batch.scalars.next_lap_left[i] = 0.88f - 0.02f * i;
    other.scalars.lap_left[i] = 0.2f;
    other.scalars.next_lap_left[i] = 0.2f;
  }
  ASSERT_TRUE(a->Step(batch, 32, 0, 32, nullptr).ok());
  ASSERT_TRUE(b->Step(other, 32, 0, 32, nullptr).ok());
  EXPECT_EQ(Params(a->q()), Params(b->q()));  // Q does not see it
  EXPECT_NE(Params(a->s()), Params(b->s()));
}

// Side inputs before fc1 only, and also before the head.
INSTANTIATE_TEST_SUITE_P(SideInputs, LapLeftTest, ::testing::Bool(),
                         [](const auto& info) {
                           return info.param ? "AlsoToTheHead" : "Fc1Only";
                         });

TEST(UpdateCoreTest, CheckpointRoundTripContinuesBitwise) {
  const std::string path = ::testing::TempDir() + "/update_core_test_" +
                           std::to_string(::getpid()) + ".ckpt";
  auto a = MakeCore();
  const DecodedBatch batch = SyntheticBatch(*a, 64);
  for (int i = 0; i < 3; ++i)
    ASSERT_TRUE(a->Step(batch, 32, 32, 32, nullptr).ok());
  a->CopyTargets();
  ASSERT_TRUE(a->Step(batch, 32, 32, 32, nullptr).ok());
  proto::LearnerCheckpointHeader h;
  h.set_learner_step(4);
  h.set_weights_version(2);
  ASSERT_TRUE(SaveLearnerCheckpoint(path, h, a.get()).ok());

  auto b = MakeCore();
  auto loaded = LoadLearnerCheckpoint(path, b.get());
  ASSERT_TRUE(loaded.ok()) << loaded.status();
  EXPECT_EQ(loaded->learner_step(), 4u);
  EXPECT_EQ(loaded->weights_version(), 2u);
  EXPECT_EQ(Params(b->q()), Params(a->q()));
  EXPECT_EQ(Params(b->q_target()), Params(a->q_target()));
  EXPECT_EQ(Params(b->p()), Params(a->p()));
  EXPECT_EQ(Params(b->p_target()), Params(a->p_target()));
  EXPECT_EQ(b->q_trainer().adam().step(), a->q_trainer().adam().step());
  // The next update is identical: Adam moments came back too.
  auto ra = a->Step(batch, 32, 32, 32, nullptr);
  auto rb = b->Step(batch, 32, 32, 32, nullptr);
  ASSERT_TRUE(ra.ok() && rb.ok());
  EXPECT_EQ(ra->q_loss, rb->q_loss);
  EXPECT_EQ(Params(b->q()), Params(a->q()));
  EXPECT_EQ(Params(b->p()), Params(a->p()));

  // A flipped byte is detected.
  {
    std::fstream f(path, std::ios::in | std::ios::out | std::ios::binary);
    f.seekg(100);
    const char byte = static_cast<char>(f.get());
    f.seekp(100);
    f.put(static_cast<char>(byte ^ 0x5a));
  }
  auto c = MakeCore();
  EXPECT_EQ(LoadLearnerCheckpoint(path, c.get()).status().code(),
            StatusCode::kDataLoss);
  std::remove(path.c_str());
  EXPECT_EQ(LoadLearnerCheckpoint(path, c.get()).status().code(),
            StatusCode::kNotFound);
}

}  // namespace
}  // namespace xgdrl::learner
