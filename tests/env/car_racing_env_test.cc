#include "env/car_racing_env.h"

#include <gtest/gtest.h>

#include "env/env_wrappers.h"
#include "tests/env/test_tracks.h"

namespace xgdrl::env {
namespace {

std::unique_ptr<CarRacingEnv> MakeEnv(bool render = true) {
  EnvOptions options;
  options.render = render;
  StatusOr<std::unique_ptr<CarRacingEnv>> env = CarRacingEnv::Create(options);
  XG_CHECK(env.ok()) << env.status();
  return std::move(env).value();
}

Action Scripted(int i) {
  return {i % 40 < 20 ? 0.3f : -0.3f, i < 40 ? 0.6f : 0.2f, 0.0f};
}

std::vector<uint8_t> Stacked(const FrameStack& f) {
  std::vector<uint8_t> out(f.size());
  f.WriteUint8(out.data());
  return out;
}

TEST(CarRacingEnvTest, SameSeedSameImagesAndRewards) {
  auto a = MakeEnv(), b = MakeEnv();
  ASSERT_TRUE(a->Reset(3).ok());
  ASSERT_TRUE(b->Reset(3).ok());
  ASSERT_EQ(a->observation().size(), static_cast<size_t>(kStateBytes));
  EXPECT_EQ(a->observation(), b->observation());
  const std::vector<uint8_t> reset_frame = a->observation();
  for (int i = 0; i < 60; ++i) {
    StatusOr<StepResult> ra = a->Step(Scripted(i));
    StatusOr<StepResult> rb = b->Step(Scripted(i));
    ASSERT_TRUE(ra.ok() && rb.ok());
    ASSERT_EQ(ra->reward, rb->reward);
    ASSERT_EQ(a->observation(), b->observation()) << "step " << i;
  }
  EXPECT_NE(a->observation(), reset_frame);
  EXPECT_EQ(Stacked(a->frames()), Stacked(b->frames()));
}

TEST(CarRacingEnvTest, RenderingDoesNotChangeThePhysics) {
  auto drawn = MakeEnv(true), blind = MakeEnv(false);
  ASSERT_TRUE(drawn->Reset(8).ok());
  ASSERT_TRUE(blind->Reset(8).ok());
  EXPECT_TRUE(blind->observation().empty());
  for (int i = 0; i < 80; ++i) {
    StatusOr<StepResult> r1 = drawn->Step(Scripted(i));
    StatusOr<StepResult> r2 = blind->Step(Scripted(i));
    ASSERT_TRUE(r1.ok() && r2.ok());
    ASSERT_EQ(r1->reward, r2->reward);
    ASSERT_EQ(drawn->sim().hull_x(), blind->sim().hull_x());
  }
  EXPECT_TRUE(blind->observation().empty());
  EXPECT_EQ(blind->RenderLastStep().code(), StatusCode::kFailedPrecondition);
  EXPECT_EQ(blind->Step({2, 0, 0}).status().code(),
            StatusCode::kInvalidArgument);
}

TEST(FrameSkipEnvTest, SumsRewardsAndRendersOnlyTheLastFrame) {
  auto skipped = MakeEnv(), plain = MakeEnv();
  ASSERT_TRUE(skipped->Reset(5).ok());
  ASSERT_TRUE(plain->Reset(5).ok());
  FrameSkipEnv skip(skipped.get(), 3);
  std::vector<uint8_t> gray;
  FrameStack expected;
  ASSERT_TRUE(ToGray(plain->observation(), kStateWidth, kStateHeight,
                     GrayWeights::kPaper, &gray)
                  .ok());
  ASSERT_TRUE(expected.Reset(gray).ok());
  for (int k = 0; k < 20; ++k) {
    const Action a = Scripted(3 * k);
    StatusOr<SkipStepResult> s = skip.Step(a);
    ASSERT_TRUE(s.ok());
    EXPECT_EQ(s->env_steps, 3);
    double sum = 0;
    for (int i = 0; i < 3; ++i) sum += plain->Step(a)->reward;
    ASSERT_EQ(s->reward, sum);
    ASSERT_EQ(skipped->observation(), plain->observation());
    ASSERT_TRUE(ToGray(plain->observation(), kStateWidth, kStateHeight,
                       GrayWeights::kPaper, &gray)
                    .ok());
    ASSERT_TRUE(expected.Push(gray).ok());
  }
  // The stack saw one frame per agent step, not one per env step.
  EXPECT_EQ(Stacked(skipped->frames()), Stacked(expected));
}

TEST(FrameSkipEnvTest, StopsAtTheEpisodeEndAndRendersIt) {
  auto env = MakeEnv();
  env->Reset(CircleTrack(300));  // off the playfield at the first step
  const std::vector<uint8_t> reset_frame = env->observation();
  FrameSkipEnv skip(env.get(), 4);
  StatusOr<SkipStepResult> s = skip.Step({0, 0, 0});
  ASSERT_TRUE(s.ok());
  EXPECT_EQ(s->env_steps, 1);
  EXPECT_TRUE(s->terminated);
  EXPECT_EQ(s->reward, -100);
  EXPECT_TRUE(env->last_step_rendered());
  EXPECT_NE(env->observation(), reset_frame);  // the zoom moved on
}

TEST(PaperProtocolTest, FullGasBonusOnlyForGasOneBrakeZero) {
  auto a = MakeEnv(false), b = MakeEnv(false);
  ASSERT_TRUE(a->Reset(1).ok());
  ASSERT_TRUE(b->Reset(1).ok());
  PaperProtocol protocol(a.get());
  protocol.BeginEpisode();
  FrameSkipEnv reference(b.get(), 3);
  for (int k = 0; k < 30; ++k) {
    const Action act = k % 2 == 0 ? Action{0, 1, 0} : Action{0, 1, 0.2f};
    StatusOr<ProtocolStepResult> p = protocol.Step(act);
    StatusOr<SkipStepResult> r = reference.Step(act);
    ASSERT_TRUE(p.ok() && r.ok());
    EXPECT_EQ(p->raw_reward, r->reward);
    EXPECT_EQ(p->reward, k % 2 == 0 ? 1.5 * r->reward : r->reward) << k;
  }
}

TEST(PaperProtocolTest, EndsWhenTheShapedTotalGoesNegative) {
  auto env = MakeEnv(false);
  ASSERT_TRUE(env->Reset(0).ok());
  PaperProtocol protocol(env.get());
  protocol.BeginEpisode();
  // Standing still: +2000/N - 0.3 first, then -0.3 per agent step.
  int steps = 0;
  StatusOr<ProtocolStepResult> p = ProtocolStepResult{};
  do {
    p = protocol.Step({0, 0, 1});
    ASSERT_TRUE(p.ok());
    ++steps;
  } while (!p->done());
  EXPECT_TRUE(p->early_stop);
  EXPECT_FALSE(p->terminated);
  EXPECT_LT(protocol.shaped_total(), 0);
  EXPECT_EQ(steps, 21);  // 2000/319 - 0.3 * k < 0 first at k = 21
  EXPECT_EQ(protocol.Step({0, 0, 1}).status().code(),
            StatusCode::kFailedPrecondition);
  protocol.BeginEpisode();
  EXPECT_TRUE(protocol.Step({0, 0, 1}).ok());  // env episode still running
}

TEST(PaperProtocolTest, EndsAfterConsecutiveNegativesPastTheGrace) {
  auto env = MakeEnv(false);
  ASSERT_TRUE(env->Reset(0).ok());
  ProtocolOptions options;
  options.negative_grace_steps = 2;
  options.negative_patience = 5;
  PaperProtocol protocol(env.get(), options);
  protocol.BeginEpisode();
  StatusOr<ProtocolStepResult> p = ProtocolStepResult{};
  do {
    p = protocol.Step({0, 0, 1});
    ASSERT_TRUE(p.ok());
  } while (!p->done());
  EXPECT_TRUE(p->early_stop);
  EXPECT_EQ(protocol.agent_steps(), 7);  // negatives counted at steps 3..7
  EXPECT_GT(protocol.shaped_total(), 0);
}

TEST(PaperProtocolTest, RulesSwitchOffAndTheFrameLimitCuts) {
  auto env = MakeEnv(false);
  ASSERT_TRUE(env->Reset(0).ok());
  ProtocolOptions options;
  options.negative_patience = 0;  // off
  options.end_on_negative_return = false;
  options.max_env_frames = 100;
  PaperProtocol protocol(env.get(), options);
  protocol.BeginEpisode();
  // Standing still goes negative at agent step 21 (see above); only the
  // frame limit ends it: 34 agent steps of 3 frames reach 100 frames.
  StatusOr<ProtocolStepResult> p = ProtocolStepResult{};
  do {
    p = protocol.Step({0, 0, 1});
    ASSERT_TRUE(p.ok());
    EXPECT_EQ(p->env_steps, 3);
  } while (!p->done());
  EXPECT_TRUE(p->early_stop);
  EXPECT_FALSE(p->terminated || p->truncated);
  EXPECT_EQ(protocol.agent_steps(), 34);
  EXPECT_EQ(protocol.env_frames(), 102);
  EXPECT_LT(protocol.shaped_total(), 0);
}

TEST(CarRacingEnvTest, RestoreGivesTheSameImagesAgain) {
  auto env = MakeEnv();
  ASSERT_TRUE(env->Reset(6).ok());
  for (int i = 0; i < 70; ++i) ASSERT_TRUE(env->Step(Scripted(i)).ok());
  const EnvSnapshot snap = env->Snapshot();
  std::vector<std::vector<uint8_t>> obs, stacks;
  for (int i = 70; i < 100; ++i) {
    ASSERT_TRUE(env->Step(Scripted(i)).ok());
    obs.push_back(env->observation());
    stacks.push_back(Stacked(env->frames()));
  }
  for (int round = 0; round < 2; ++round) {
    ASSERT_TRUE(env->Restore(snap).ok());
    EXPECT_EQ(env->observation(), snap.observation);
    for (int i = 70; i < 100; ++i) {
      ASSERT_TRUE(env->Step(Scripted(i)).ok());
      ASSERT_EQ(env->observation(), obs[i - 70]) << i;
      ASSERT_EQ(Stacked(env->frames()), stacks[i - 70]) << i;
    }
  }
}

TEST(CarRacingEnvTest, HumanViewHasTheRightSize) {
  auto env = MakeEnv(false);
  std::vector<uint8_t> rgb;
  EXPECT_EQ(env->RenderHuman(&rgb).code(), StatusCode::kFailedPrecondition);
  ASSERT_TRUE(env->Reset(0).ok());
  ASSERT_TRUE(env->RenderHuman(&rgb).ok());
  EXPECT_EQ(rgb.size(), static_cast<size_t>(kHumanBytes));
}

}  // namespace
}  // namespace xgdrl::env
