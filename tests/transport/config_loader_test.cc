#include "transport/config_loader.h"

#include <gtest/gtest.h>

namespace xgdrl::transport {
namespace {

TEST(ConfigLoaderTest, PresetsLoadAndValidate) {
  for (const char* path : {"orchestration/configs/paper.textproto",
                           "orchestration/configs/smoke.textproto"}) {
    auto config = LoadRunConfigFile(path);
    ASSERT_TRUE(config.ok()) << config.status();
    EXPECT_TRUE(ValidateRunConfig(*config).ok())
        << path << ": " << ValidateRunConfig(*config);
  }
}

TEST(ConfigLoaderTest, PaperPresetHasThePaperHyperparameters) {
  auto c = LoadRunConfigFile("orchestration/configs/paper.textproto");
  ASSERT_TRUE(c.ok()) << c.status();
  EXPECT_EQ(c->env().num_actions(), 12u);
  EXPECT_EQ(c->env().frame_stack(), 3u);
  EXPECT_EQ(c->env().frame_skip(), 3u);
  EXPECT_FLOAT_EQ(c->env().gas_reward_scale(), 1.5f);
  EXPECT_EQ(c->env().negative_streak_limit(), 25u);
  EXPECT_EQ(c->env().negative_streak_after_steps(), 100u);
  EXPECT_TRUE(c->env().end_on_negative_return());
  EXPECT_DOUBLE_EQ(c->learner().gamma(), 0.95);
  EXPECT_DOUBLE_EQ(c->learner().learning_rate(), 1e-3);
  EXPECT_EQ(c->learner().batch_size(), 64u);
  EXPECT_EQ(c->learner().target_update().every_episodes(), 5u);
  EXPECT_EQ(c->replay().capacity(), 5000u);
  EXPECT_DOUBLE_EQ(c->actor().epsilon().start(), 1.0);
  EXPECT_DOUBLE_EQ(c->actor().epsilon().decay(), 0.9999);
  EXPECT_DOUBLE_EQ(c->actor().epsilon().min(), 0.1);
}

TEST(ConfigLoaderTest, ParseErrorNamesLineAndColumn) {
  auto c =
      ParseRunConfig("seed: 3\nlearner {\n  batch_sise: 4\n}\n", "x.textproto");
  ASSERT_FALSE(c.ok());
  EXPECT_EQ(c.status().code(), StatusCode::kInvalidArgument);
  EXPECT_NE(c.status().message().find("x.textproto:3:"), std::string::npos)
      << c.status();
  EXPECT_NE(c.status().message().find("batch_sise"), std::string::npos);
  EXPECT_EQ(LoadRunConfigFile("/nonexistent/c.textproto").status().code(),
            StatusCode::kNotFound);
}

TEST(ConfigLoaderTest, OverridesSetScalarsEnumsStringsAndOneofs) {
  auto c = LoadRunConfigFile("orchestration/configs/paper.textproto");
  ASSERT_TRUE(c.ok());
  ASSERT_TRUE(ApplyConfigOverrides(
                  {"learner.batch_size=32", "replay.sampler=PRIORITIZED",
                   "endpoints.replay=tcp://10.0.0.1:7000",
                   "learner.target_update.every_steps=100",
                   "learner.double_dqn=true", "seed=9"},
                  &*c)
                  .ok());
  EXPECT_EQ(c->learner().batch_size(), 32u);
  EXPECT_EQ(c->replay().sampler(), proto::ReplayConfig::PRIORITIZED);
  EXPECT_EQ(c->endpoints().replay(), "tcp://10.0.0.1:7000");
  EXPECT_EQ(c->learner().target_update().every_steps(), 100u);
  EXPECT_FALSE(c->learner().target_update().has_every_episodes());
  EXPECT_TRUE(c->learner().double_dqn());
  EXPECT_EQ(c->seed(), 9u);
}

TEST(ConfigLoaderTest, BadOverridesAreRejected) {
  proto::RunConfig c;
  for (const char* bad :
       {"learner.batch_size", "learner.nope=1", "learner.batch_size=abc",
        "learner=3", "seed.x=1", "replay.sampler=SOMETIMES",
        "learner.batch_size=-1"}) {
    Status s = ApplyConfigOverride(bad, &c);
    EXPECT_EQ(s.code(), StatusCode::kInvalidArgument) << bad;
  }
}

// The annealed learning rate needs a budget to anneal over.
TEST(ConfigLoaderTest, FinalLearningRateNeedsABudget) {
  auto c = LoadRunConfigFile("orchestration/configs/paper.textproto");
  ASSERT_TRUE(c.ok());
  ASSERT_TRUE(ApplyConfigOverride("learner.max_wall_time_s=0", &*c).ok());
  ASSERT_TRUE(ApplyConfigOverride("learner.max_env_frames=0", &*c).ok());
  ASSERT_TRUE(
      ApplyConfigOverride("learner.learning_rate_final=1e-5", &*c).ok());
  EXPECT_NE(ValidateLearnerConfig(*c).message().find("budget"),
            std::string::npos);
  ASSERT_TRUE(ApplyConfigOverride("learner.max_env_frames=1000000", &*c).ok());
  EXPECT_TRUE(ValidateLearnerConfig(*c).ok());
  ASSERT_TRUE(ApplyConfigOverride("learner.learning_rate_final=-1", &*c).ok());
  EXPECT_FALSE(ValidateLearnerConfig(*c).ok());
  ASSERT_TRUE(ApplyConfigOverride("learner.learning_rate_final=inf", &*c).ok());
  EXPECT_FALSE(ValidateLearnerConfig(*c).ok());
}

TEST(ConfigLoaderTest, ValidationCatchesOutOfRangeValues) {
  auto c = LoadRunConfigFile("orchestration/configs/paper.textproto");
  ASSERT_TRUE(c.ok());
  ASSERT_TRUE(
      ApplyConfigOverride("replay.samples_per_insert_tolerance=0.5", &*c).ok());
  EXPECT_FALSE(ValidateReplayConfig(*c).ok());
  ASSERT_TRUE(ApplyConfigOverride("replay.samples_per_insert=0", &*c).ok());
  EXPECT_TRUE(ValidateReplayConfig(*c).ok());
  ASSERT_TRUE(ApplyConfigOverride("replay.min_size_to_sample=6000", &*c).ok());
  EXPECT_FALSE(ValidateReplayConfig(*c).ok());
  ASSERT_TRUE(ApplyConfigOverride("learner.gamma=1.5", &*c).ok());
  EXPECT_FALSE(ValidateLearnerConfig(*c).ok());
  // Beyond the simulator's 1000-frame TimeLimit a limit would be a lie.
  ASSERT_TRUE(ApplyConfigOverride("env.max_frames=1000", &*c).ok());
  EXPECT_TRUE(ValidateEnvConfig(*c).ok());
  ASSERT_TRUE(ApplyConfigOverride("env.max_frames=1001", &*c).ok());
  EXPECT_FALSE(ValidateEnvConfig(*c).ok());
  ASSERT_TRUE(ApplyConfigOverride("env.max_frames=1000", &*c).ok());
  // The lap rule is Gymnasium's, fixed in the simulator: every tile.
  ASSERT_TRUE(ApplyConfigOverride("env.lap_complete_fraction=1", &*c).ok());
  EXPECT_NE(ValidateEnvConfig(*c).message().find("every tile"),
            std::string::npos);
  ASSERT_TRUE(ApplyConfigOverride("env.lap_complete_fraction=0.95", &*c).ok());
  EXPECT_TRUE(ValidateEnvConfig(*c).ok());
  ASSERT_TRUE(ApplyConfigOverride("env.brake=0.8", &*c).ok());
  EXPECT_TRUE(ValidateEnvConfig(*c).ok());
  ASSERT_TRUE(ApplyConfigOverride("env.brake=1.5", &*c).ok());
  EXPECT_NE(ValidateEnvConfig(*c).message().find("env.brake"),
            std::string::npos);
  ASSERT_TRUE(ApplyConfigOverride("env.brake=nan", &*c).ok());
  EXPECT_FALSE(ValidateEnvConfig(*c).ok());
  ASSERT_TRUE(ApplyConfigOverride("env.brake=0", &*c).ok());
  // A chunk the rate limiter could never admit is caught up front.
  auto d = LoadRunConfigFile("orchestration/configs/paper.textproto");
  ASSERT_TRUE(d.ok());
  EXPECT_TRUE(ValidateActorConfig(*d).ok());
  ASSERT_TRUE(ApplyConfigOverride("actor.chunk_transitions=101", &*d).ok());
  EXPECT_FALSE(ValidateActorConfig(*d).ok());
  // The lap left is the success network's second input: the time first.
  auto e = LoadRunConfigFile("orchestration/configs/solve.textproto");
  ASSERT_TRUE(e.ok());
  ASSERT_TRUE(
      ApplyConfigOverride("learner.success_p.lap_input=true", &*e).ok());
  EXPECT_TRUE(ValidateLearnerConfig(*e).ok());
  ASSERT_TRUE(
      ApplyConfigOverride("learner.success_p.side_inputs_to_head=true", &*e)
          .ok());
  ASSERT_TRUE(ApplyConfigOverride("learner.success_p.lap_input=false", &*e)
                  .ok());  // (lap_input alone would be refused first)
  ASSERT_TRUE(
      ApplyConfigOverride("learner.success_p.time_input=false", &*e).ok());
  EXPECT_FALSE(ValidateLearnerConfig(*e).ok());
}

// The state shape is read in one place, and a value that does not fit an
// int is refused rather than wrapped into range.
TEST(ConfigLoaderTest, StateSpecOfIsTheEnvSectionsShape) {
  auto c = LoadRunConfigFile("orchestration/configs/solve.textproto");
  ASSERT_TRUE(c.ok());
  ASSERT_TRUE(ValidateEnvConfig(*c).ok());
  const StateSpec spec = StateSpecOf(*c);
  EXPECT_EQ(spec.frame_stack, 4);
  EXPECT_EQ(spec.frame_size, 96);
  EXPECT_EQ(spec.num_actions, 12);

  ASSERT_TRUE(ApplyConfigOverride("env.frame_stack=2147483652", &*c).ok());
  const Status s = ValidateEnvConfig(*c);
  EXPECT_EQ(s.code(), StatusCode::kInvalidArgument);
  EXPECT_NE(s.message().find("env.frame_stack must be in [1, 16]"),
            std::string::npos)
      << s;
  ASSERT_TRUE(ApplyConfigOverride("env.frame_stack=4", &*c).ok());
  ASSERT_TRUE(ApplyConfigOverride("env.num_actions=300", &*c).ok());
  EXPECT_NE(ValidateEnvConfig(*c).message().find("env.num_actions"),
            std::string::npos);
}

// env.steer: a --set replaces the whole list ("a,b,c" or "[a,b,c]"); its
// values must be in [-1, 1] and strictly increasing (that num_actions is 4 x
// their count is agent::ActionSetOf's check, AgentEnvTest).
TEST(ConfigLoaderTest, SteerValuesAreOneListInRangeAndIncreasing) {
  auto c = LoadRunConfigFile("orchestration/configs/solve.textproto");
  ASSERT_TRUE(c.ok());
  ASSERT_TRUE(ApplyConfigOverride("env.steer=-1,-0.2,0,0.2,1", &*c).ok());
  ASSERT_EQ(c->env().steer_size(), 5);
  EXPECT_FLOAT_EQ(c->env().steer(1), -0.2f);
  EXPECT_TRUE(ValidateEnvConfig(*c).ok()) << ValidateEnvConfig(*c);
  ASSERT_TRUE(ApplyConfigOverride("env.steer=[-1,1]", &*c).ok());
  ASSERT_EQ(c->env().steer_size(), 2);  // replaced, not appended
  EXPECT_TRUE(ValidateEnvConfig(*c).ok());
  for (const char* bad : {"env.steer=1,-1", "env.steer=0,0", "env.steer=-2,0",
                          "env.steer=0,nan"}) {
    ASSERT_TRUE(ApplyConfigOverride(bad, &*c).ok()) << bad;
    const Status s = ValidateEnvConfig(*c);
    EXPECT_NE(s.message().find("env.steer values must be in [-1, 1] and "
                               "strictly increasing"),
              std::string::npos)
        << bad << ": " << s;
  }
  ASSERT_TRUE(ApplyConfigOverride("env.steer=1,2,3,4,5,6,7,8,9,10", &*c).ok());
  EXPECT_NE(ValidateEnvConfig(*c).message().find("at most 9"),
            std::string::npos);
  EXPECT_FALSE(ApplyConfigOverride("env.steer=1,x", &*c).ok());
  EXPECT_FALSE(ApplyConfigOverride("env.steer=1] steer: [2", &*c).ok());
  ASSERT_TRUE(ApplyConfigOverride("env.steer=", &*c).ok());
  EXPECT_EQ(c->env().steer_size(), 0);
  EXPECT_TRUE(ValidateEnvConfig(*c).ok());
}

// The state canvas: cpu unless the config names osmesa; anything else is
// refused with the field's name.
TEST(ConfigLoaderTest, StateBackendDefaultsToCpuAndUnknownNamesAreRefused) {
  auto c = LoadRunConfigFile("orchestration/configs/paper.textproto");
  ASSERT_TRUE(c.ok());
  EXPECT_EQ(StateSpecOf(*c).state_backend, "cpu");
  ASSERT_TRUE(ApplyConfigOverride("env.state_backend=osmesa", &*c).ok());
  EXPECT_TRUE(ValidateEnvConfig(*c).ok());
  EXPECT_EQ(StateSpecOf(*c).state_backend, "osmesa");
  ASSERT_TRUE(ApplyConfigOverride("env.state_backend=vulkan", &*c).ok());
  const Status s = ValidateEnvConfig(*c);
  EXPECT_EQ(s.code(), StatusCode::kInvalidArgument);
  EXPECT_NE(s.message().find("env.state_backend"), std::string::npos) << s;
  EXPECT_NE(s.message().find("vulkan"), std::string::npos) << s;
}

}  // namespace
}  // namespace xgdrl::transport
