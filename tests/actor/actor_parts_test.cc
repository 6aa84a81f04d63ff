// The actor's small parts: epsilon schedule, config-driven env protocol,
// local policy weight switching.
#include <gtest/gtest.h>

#include <cmath>

#include "actor/epsilon.h"
#include "agent/agent_env.h"
#include "agent/policy.h"
#include "nn/io/proto_convert.h"
#include "tests/actor/replay_thread.h"

namespace xgdrl::actor {
namespace {

using agent::AgentEnv;  // the agent library's parts, tested with the actor's
using agent::AgentStep;
using agent::LocalPolicy;

TEST(EpsilonScheduleTest, DecaysPerStepDownToTheFloor) {
  proto::EpsilonSchedule config;
  config.set_start(1.0);
  config.set_decay(0.5);
  config.set_min(0.1);
  EpsilonSchedule eps(config);
  EXPECT_DOUBLE_EQ(eps.value(), 1.0);
  eps.Step();
  EXPECT_DOUBLE_EQ(eps.value(), 0.5);
  eps.Step();
  eps.Step();
  EXPECT_DOUBLE_EQ(eps.value(), 0.125);
  eps.Step();  // 0.0625 is below the floor
  EXPECT_DOUBLE_EQ(eps.value(), 0.1);
  eps.Step();
  EXPECT_DOUBLE_EQ(eps.value(), 0.1);
  EXPECT_EQ(eps.steps(), 5u);
}

TEST(EpsilonScheduleTest, PaperScheduleReachesTheFloorAfter23kSteps) {
  proto::EpsilonSchedule paper;
  paper.set_start(1.0);
  paper.set_decay(0.9999);
  paper.set_min(0.1);
  EpsilonSchedule p(paper);
  for (int i = 0; i < 1000; ++i) p.Step();
  EXPECT_NEAR(p.value(), std::pow(0.9999, 1000), 1e-9);
  for (int i = 0; i < 22000; ++i) p.Step();
  EXPECT_GT(p.value(), 0.1);  // 0.9999^23000 = 0.1003; ^23100 = 0.0993
  for (int i = 0; i < 100; ++i) p.Step();
  EXPECT_DOUBLE_EQ(p.value(), 0.1);
}

TEST(EpsilonScheduleTest, ActorStepsClockIgnoresTheLearnerStep) {
  proto::EpsilonSchedule config;
  config.set_start(1.0);
  config.set_decay(0.5);
  config.set_min(0.1);
  config.set_clock(proto::ACTOR_STEPS);
  EpsilonSchedule eps(config);
  eps.ObserveLearner(3, 0);
  EXPECT_DOUBLE_EQ(eps.value(), 1.0);
  eps.Step();
  EXPECT_DOUBLE_EQ(eps.value(), 0.5);
}

TEST(EpsilonScheduleTest, GlobalStepsClockFollowsTheLearnerStepOnly) {
  proto::EpsilonSchedule config;
  config.set_start(0.8);
  config.set_decay(0.5);
  config.set_min(0.1);
  config.set_clock(proto::GLOBAL_STEPS);
  EpsilonSchedule eps(config);
  EXPECT_DOUBLE_EQ(eps.value(), 0.8);  // no weights yet
  eps.Step();
  eps.Step();
  EXPECT_DOUBLE_EQ(eps.value(), 0.8);  // own steps do not decay it
  EXPECT_EQ(eps.steps(), 2u);
  eps.ObserveLearner(2, 0);
  EXPECT_DOUBLE_EQ(eps.value(), 0.2);  // 0.8 * 0.5^2
  eps.ObserveLearner(1, 0);            // a restarted learner goes back
  EXPECT_DOUBLE_EQ(eps.value(), 0.4);
  eps.ObserveLearner(3, 0);  // 0.1 is the floor
  EXPECT_DOUBLE_EQ(eps.value(), 0.1);
  eps.ObserveLearner(1000000, 0);
  EXPECT_DOUBLE_EQ(eps.value(), 0.1);
}

TEST(EpsilonScheduleTest, GlobalStepsMatchesOneAgentDecayingPerStep) {
  proto::EpsilonSchedule paper;
  paper.set_start(1.0);
  paper.set_decay(0.9999);
  paper.set_min(0.1);
  EpsilonSchedule single(paper);
  paper.set_clock(proto::GLOBAL_STEPS);
  EpsilonSchedule global(paper);
  for (int i = 0; i < 12345; ++i) single.Step();
  global.ObserveLearner(12345, 0);
  EXPECT_NEAR(global.value(), single.value(), 1e-9);
}

TEST(EpsilonScheduleTest, GlobalFramesClockIsLinearInClusterFrames) {
  proto::EpsilonSchedule config;
  config.set_start(1.0);
  config.set_min(0.1);
  config.set_clock(proto::GLOBAL_FRAMES);
  config.set_decay_frames(1000);
  EpsilonSchedule eps(config);
  eps.Step();
  EXPECT_DOUBLE_EQ(eps.value(), 1.0);  // own steps do not count
  eps.ObserveLearner(123, 500);
  EXPECT_DOUBLE_EQ(eps.value(), 0.55);
  eps.ObserveLearner(0, 5000);
  EXPECT_DOUBLE_EQ(eps.value(), 0.1);
}

TEST(EpsilonScheduleTest, ApexFloorsSpreadOverActors) {
  proto::EpsilonSchedule config;
  config.set_start(1.0);
  config.set_min(0.0);
  config.set_clock(proto::GLOBAL_FRAMES);
  config.set_decay_frames(10);
  config.set_apex_base(0.4);
  config.set_apex_alpha(7);
  EpsilonSchedule first(config, 0, 3), middle(config, 1, 3), last(config, 2, 3);
  for (EpsilonSchedule* e : {&first, &middle, &last}) e->ObserveLearner(0, 100);
  EXPECT_DOUBLE_EQ(first.value(), 0.4);
  EXPECT_NEAR(middle.value(), std::pow(0.4, 4.5), 1e-12);
  EXPECT_NEAR(last.value(), std::pow(0.4, 8.0), 1e-12);
  // A floor only: early on the schedule's own value is higher.
  EpsilonSchedule early(config, 2, 3);
  EXPECT_DOUBLE_EQ(early.value(), 1.0);
}

class AgentEnvTest : public ::testing::Test {
 protected:
  void SetUp() override {
    auto env = agent::CreateEnv(StateSpec{});  // the paper's 3 frames
    ASSERT_TRUE(env.ok()) << env.status();
    env_ = std::move(*env);
    config_ = testing::SmokeConfig().env();
  }
  std::unique_ptr<env::CarRacingEnv> env_;
  proto::EnvConfig config_;
};

// The env every role steps is made from the one state spec: its stack depth
// is the spec's, and shapes the renderer or the action set cannot give are
// refused with the field named.
TEST(CreateEnvTest, FollowsTheStateSpecAndRefusesWhatTheEnvCannotGive) {
  StateSpec four;
  four.frame_stack = 4;
  auto env = agent::CreateEnv(four, /*render=*/false);
  ASSERT_TRUE(env.ok()) << env.status();
  EXPECT_EQ((*env)->frames().depth(), 4);

  struct Case {
    StateSpec spec;
    const char* message;
  };
  const Case refused[] = {
      {{4, 84, 12}, "env.frame_size must be 96"},
      {{4, 96, 5}, "env.num_actions must be 4 x the steer values"},
      {{4, 96, 40}, "env.num_actions must be 4 x the steer values"},
      {{0, 96, 12}, "env.frame_stack must be in [1, 16]"},
  };
  for (const Case& c : refused) {
    const Status s = agent::CreateEnv(c.spec, false).status();
    EXPECT_EQ(s.code(), StatusCode::kInvalidArgument) << c.message;
    EXPECT_NE(s.message().find(c.message), std::string::npos) << s;
  }
}

TEST_F(AgentEnvTest, TimeLimitInEnvFramesTruncates) {
  config_.set_protocol(proto::EnvConfig::GYMNASIUM);
  config_.set_max_frames(30);
  AgentEnv agent(env_.get(), config_);
  ASSERT_TRUE(agent.Reset(3).ok());
  AgentStep step;
  int steps = 0;
  while (!step.done()) {
    auto s = agent.Step({0.0f, 0.5f, 0.0f});
    ASSERT_TRUE(s.ok()) << s.status();
    step = *s;
    ++steps;
  }
  EXPECT_EQ(steps, 10);
  EXPECT_EQ(agent.env_frames(), 30);
  EXPECT_TRUE(step.truncated);
  EXPECT_FALSE(step.terminal);
  EXPECT_EQ(agent.Step({}).status().code(), StatusCode::kFailedPrecondition);
}

// Discrete actions brake at the config's env.brake (0: the paper's 0.2),
// the same as stepping the continuous action itself.
TEST_F(AgentEnvTest, DiscreteActionsBrakeAtTheConfiguredBrake) {
  config_.set_protocol(proto::EnvConfig::GYMNASIUM);
  config_.set_max_frames(1000);
  // Speed after 15 steps of full gas then 5 of "straight + coast + brake"
  // (index 7), either by index or by the continuous action.
  auto speed_after_braking = [&](float brake, bool by_index) {
    proto::EnvConfig c = config_;
    c.set_brake(brake);
    AgentEnv agent(env_.get(), c);
    EXPECT_TRUE(agent.Reset(3).ok());
    for (int i = 0; i < 15; ++i) EXPECT_TRUE(agent.StepDiscrete(4).ok());
    const float applied = brake > 0 ? brake : env::kPaperBrake;
    for (int i = 0; i < 5; ++i) {
      EXPECT_TRUE(
          (by_index ? agent.StepDiscrete(7) : agent.Step({0.0f, 0.0f, applied}))
              .ok());
    }
    return env_->sim().speed();
  };
  const double paper = speed_after_braking(0, true);
  EXPECT_EQ(paper, speed_after_braking(0.2f, true));
  EXPECT_EQ(paper, speed_after_braking(0, false));
  const double strong = speed_after_braking(0.8f, true);
  EXPECT_EQ(strong, speed_after_braking(0.8f, false));
  EXPECT_LT(strong, paper - 1.0);  // units/s: the stronger brake slows more
  AgentEnv agent(env_.get(), config_);
  ASSERT_TRUE(agent.Reset(3).ok());
  EXPECT_EQ(agent.StepDiscrete(12).status().code(), StatusCode::kOutOfRange);
}

// env.steer sets the discrete set: with -1, -0.2, 0, 0.2, 1 there are 20
// actions, and index 3 ("right 0.2 + gas + brake") drives as the continuous
// action (0.2, 1, brake) does; index 20 is out of the set.
TEST_F(AgentEnvTest, TheConfiguredSteerValuesMakeTheDiscreteSet) {
  config_.set_protocol(proto::EnvConfig::GYMNASIUM);
  config_.set_max_frames(1000);
  config_.set_brake(0.8f);
  for (float s : {-1.0f, -0.2f, 0.0f, 0.2f, 1.0f}) config_.add_steer(s);
  config_.set_num_actions(20);
  auto heading_after = [&](bool by_index) {
    AgentEnv agent(env_.get(), config_);
    EXPECT_EQ(agent.actions().size(), 20);
    EXPECT_TRUE(agent.Reset(3).ok());
    for (int i = 0; i < 10; ++i) {
      EXPECT_TRUE(
          (by_index ? agent.StepDiscrete(8) : agent.Step({0.2f, 1, 0})).ok());
    }
    for (int i = 0; i < 3; ++i) {
      EXPECT_TRUE(
          (by_index ? agent.StepDiscrete(3) : agent.Step({0.2f, 1, 0.8f}))
              .ok());
    }
    return std::make_pair(env_->sim().hull_angle(), env_->sim().speed());
  };
  // The config's action count must be the set's.
  EXPECT_EQ(agent::ActionSetOf(config_)->size(), 20);
  proto::EnvConfig twelve = config_;
  twelve.set_num_actions(12);
  const Status s = agent::ActionSetOf(twelve).status();
  EXPECT_NE(s.message().find("env.num_actions must be 4 x the steer values "
                             "(20 for 5), got 12"),
            std::string::npos)
      << s;
  twelve.clear_steer();
  EXPECT_EQ(agent::ActionSetOf(twelve)->size(), 12);
  const auto by_index = heading_after(true);
  EXPECT_EQ(by_index, heading_after(false));
  // Half lock ("right 0.2 + gas", 8; the joint stops at 0.4 rad) turns the
  // car less than full lock
  // ("right + gas", 9) over the same steps from the start.
  AgentEnv agent(env_.get(), config_);
  auto turn_by = [&](int action) {
    EXPECT_TRUE(agent.Reset(3).ok());
    const double start = env_->sim().hull_angle();
    for (int i = 0; i < 15; ++i) EXPECT_TRUE(agent.StepDiscrete(action).ok());
    return std::fabs(env_->sim().hull_angle() - start);
  };
  const double half = turn_by(8), full = turn_by(9);
  EXPECT_GT(half, 0.01);
  EXPECT_LT(half, full);
  EXPECT_EQ(agent.StepDiscrete(20).status().code(), StatusCode::kOutOfRange);
}

TEST_F(AgentEnvTest, PaperShapesFullGasAndEndsOnANegativeStreak) {
  config_.set_max_frames(1000);
  config_.set_negative_streak_after_steps(2);
  config_.set_negative_streak_limit(3);
  AgentEnv agent(env_.get(), config_);
  ASSERT_TRUE(agent.Reset(3).ok());
  auto gas = agent.Step({0.0f, 1.0f, 0.0f});
  ASSERT_TRUE(gas.ok());
  EXPECT_DOUBLE_EQ(gas->reward, gas->raw_reward * 1.5);
  // Standing still only costs time: -0.1 per frame, a negative every step.
  int steps = 1;
  AgentStep step;
  while (!step.done() && steps < 50) {
    auto s = agent.Step({0.0f, 0.0f, 1.0f});
    ASSERT_TRUE(s.ok());
    step = *s;
    ++steps;
    if (!step.done()) {
      EXPECT_DOUBLE_EQ(step.reward, step.raw_reward);
    }
  }
  EXPECT_TRUE(step.truncated);
  EXPECT_FALSE(step.terminal);
  EXPECT_LE(steps, 2 + 3 + 3);  // a few tiles may still be reached at first
}

TEST(LocalPolicyTest, InstallsNewerWeightsAndKeepsThemOnABadUpdate) {
  auto net = nn::Network::Create(nn::PaperQConfig(), 11);
  ASSERT_TRUE(net.ok());
  LocalPolicy policy(StateSpec{});
  EXPECT_FALSE(policy.has_q());
  proto::WeightsUpdate update;
  update.set_version(3);
  update.set_learner_step(30);
  update.set_network(nn::WeightsToProto(**net).SerializeAsString());
  auto installed = policy.Install(update);
  ASSERT_TRUE(installed.ok()) << installed.status();
  EXPECT_TRUE(*installed);
  EXPECT_EQ(policy.version(), 3u);
  EXPECT_FALSE(policy.has_p());

  std::vector<float> state((*net)->input_size(), 0.25f);
  const std::vector<float> q = policy.Q(state.data());
  auto expected = (*net)->Forward(state.data(), 1);
  for (int a = 0; a < 12; ++a) EXPECT_EQ(q[a], expected(a, 0));

  // The same version again (the learner republishes): ignored.
  auto again = policy.Install(update);
  ASSERT_TRUE(again.ok());
  EXPECT_FALSE(*again);

  // A newer update whose network has the wrong action count is rejected.
  nn::NetConfig five = nn::PaperQConfig();
  five.num_actions = 5;
  auto other = nn::Network::Create(five, 12);
  ASSERT_TRUE(other.ok());
  update.set_version(4);
  update.set_network(nn::WeightsToProto(**other).SerializeAsString());
  EXPECT_EQ(policy.Install(update).status().code(),
            StatusCode::kFailedPrecondition);
  update.set_network("not a proto");
  EXPECT_FALSE(policy.Install(update).ok());
  EXPECT_EQ(policy.version(), 3u);
  EXPECT_EQ(policy.Q(state.data()), q);
}

}  // namespace
}  // namespace xgdrl::actor
