// The evaluator on a checkpoint written here (paper architecture, the
// learner's seeded initial weights): determinism in the seeds, independence
// of the worker count, the unmodified reward rules and the calibration set.
#include "eval/evaluator.h"

#include <algorithm>
#include <memory>
#include <string>

#include "env/action.h"
#include "eval/checkpoint_weights.h"
#include "gtest/gtest.h"
#include "learner/checkpoint.h"
#include "learner/update_core.h"
#include "tests/eval/test_checkpoint.h"
#include "transport/config_loader.h"

namespace xgdrl::eval {
namespace {

proto::RunConfig PaperConfig() {
  StatusOr<proto::RunConfig> c =
      transport::LoadRunConfigFile("orchestration/configs/paper.textproto");
  EXPECT_TRUE(c.ok()) << c.status();
  return *c;
}

using testing::WriteCheckpoint;

class EvaluatorTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    config_ = new proto::RunConfig(PaperConfig());
    StatusOr<CheckpointWeights> w = LoadCheckpointWeights(
        *config_, WriteCheckpoint(*config_, "eval_test.ckpt"));
    ASSERT_TRUE(w.ok()) << w.status();
    weights_ = new CheckpointWeights(*w);
  }
  static void TearDownTestSuite() {
    delete config_;
    delete weights_;
  }
  static EvalOptions SmallOptions() {
    EvalOptions o;
    o.episodes = 3;
    o.seed_base = 40;
    o.epsilon = 0.3;    // varied actions, so the rng streams matter
    o.max_frames = 90;  // 30 agent steps
    o.calibration_episodes = 2;
    o.calibration_interval = 10;
    o.rollouts_per_action = 2;
    o.calibration_epsilon = 0.5;
    o.horizon_steps = 6;
    return o;
  }
  static EvalResult Run(const EvalOptions& o) {
    StatusOr<EvalResult> r = RunEvaluation(*config_, weights_->weights, o);
    EXPECT_TRUE(r.ok()) << r.status();
    return r.ok() ? *r : EvalResult{};
  }
  static proto::RunConfig* config_;
  static CheckpointWeights* weights_;
};
proto::RunConfig* EvaluatorTest::config_ = nullptr;
CheckpointWeights* EvaluatorTest::weights_ = nullptr;

void ExpectSameResults(const EvalResult& a, const EvalResult& b) {
  ASSERT_EQ(a.episodes.size(), b.episodes.size());
  for (size_t i = 0; i < a.episodes.size(); ++i) {
    SCOPED_TRACE("episode " + std::to_string(i));
    EXPECT_EQ(a.episodes[i].seed, b.episodes[i].seed);
    EXPECT_EQ(a.episodes[i].episode_return, b.episodes[i].episode_return);
    EXPECT_EQ(a.episodes[i].length, b.episodes[i].length);
    EXPECT_EQ(a.episodes[i].missed_tiles, b.episodes[i].missed_tiles);
    EXPECT_EQ(a.episodes[i].action_counts, b.episodes[i].action_counts);
    EXPECT_EQ(a.episodes[i].tiles_visited, b.episodes[i].tiles_visited);
    EXPECT_EQ(a.episodes[i].lap_finished, b.episodes[i].lap_finished);
  }
  ASSERT_EQ(a.calibration.size(), b.calibration.size());
  for (size_t i = 0; i < a.calibration.size(); ++i) {
    const CalibrationSample& x = a.calibration[i];
    const CalibrationSample& y = b.calibration[i];
    EXPECT_EQ(x.episode, y.episode);
    EXPECT_EQ(x.step, y.step);
    EXPECT_EQ(x.action, y.action);
    EXPECT_EQ(x.q, y.q);
    EXPECT_EQ(x.p_learning, y.p_learning);
    EXPECT_EQ(x.p_introspection_normalized, y.p_introspection_normalized);
    EXPECT_EQ(x.rollouts_finished, y.rollouts_finished);
  }
  EXPECT_EQ(a.rollout_agent_steps, b.rollout_agent_steps);
}

TEST_F(EvaluatorTest, SameCheckpointAndSeedsGiveSameResultsForAnyWorkerCount) {
  EvalOptions o = SmallOptions();
  const EvalResult one = Run(o);
  ASSERT_EQ(one.episodes.size(), 3u);
  ExpectSameResults(one, Run(o));
  o.workers = 2;
  ExpectSameResults(one, Run(o));
  // Reloading the checkpoint gives the same networks, hence the same run.
  StatusOr<CheckpointWeights> again = LoadCheckpointWeights(
      *config_, WriteCheckpoint(*config_, "eval_test_again.ckpt"));
  ASSERT_TRUE(again.ok()) << again.status();
  StatusOr<EvalResult> reloaded =
      RunEvaluation(*config_, again->weights, SmallOptions());
  ASSERT_TRUE(reloaded.ok()) << reloaded.status();
  ExpectSameResults(one, *reloaded);
}

TEST_F(EvaluatorTest, EpisodesUseSeedBasePlusIndexAndTheSeedsMatter) {
  EvalOptions o = SmallOptions();
  o.calibration_episodes = 0;
  const EvalResult a = Run(o);
  for (int i = 0; i < 3; ++i) EXPECT_EQ(a.episodes[i].seed, 40u + i);
  o.seed_base = 41;
  const EvalResult b = Run(o);
  // Episode i of base 41 is on episode i+1's track of base 40, but with its
  // own action stream; different bases give different outcomes.
  bool differs = false;
  for (int i = 0; i < 3; ++i) {
    differs |= a.episodes[i].episode_return != b.episodes[i].episode_return;
  }
  EXPECT_TRUE(differs);
  EXPECT_TRUE(a.calibration.empty());
}

TEST_F(EvaluatorTest, UnmodifiedRewardRunsToTheFrameLimit) {
  const proto::EnvConfig e = EvalEnvConfig(config_->env(), 1000);
  EXPECT_EQ(e.protocol(), proto::EnvConfig::GYMNASIUM);
  EXPECT_EQ(e.max_frames(), 1000u);
  EXPECT_EQ(e.frame_skip(), config_->env().frame_skip());
  EXPECT_EQ(e.negative_streak_limit(), 0u);
  EXPECT_FALSE(e.end_on_negative_return());
  EXPECT_EQ(e.gas_reward_scale(), 1.0f);

  EvalOptions o = SmallOptions();
  o.calibration_episodes = 0;
  o.episodes = 2;
  o.epsilon = 0;
  o.max_frames = 1000;
  bool negative = false;
  for (const EpisodeResult& r : Run(o).episodes) {
    // Only the env ends an episode early (off the playfield or a lap).
    if (!r.off_playfield && !r.lap_finished) {
      EXPECT_EQ(r.env_frames, 1000);
      EXPECT_EQ(r.length, 334);  // 333 repeats of 3 frames and one of 1
    }
    EXPECT_GT(r.tiles_total, 0);
    EXPECT_LE(r.tiles_visited, r.tiles_total);
    // The missed tiles are exactly the unvisited ones, in order; tiles 0
    // and 1 are visited at reset.
    EXPECT_EQ(static_cast<int>(r.missed_tiles.size()),
              r.tiles_total - r.tiles_visited);
    EXPECT_TRUE(std::is_sorted(r.missed_tiles.begin(), r.missed_tiles.end()));
    ASSERT_FALSE(r.missed_tiles.empty());
    EXPECT_GE(r.missed_tiles.front(), 2);
    EXPECT_LT(r.missed_tiles.back(), r.tiles_total);
    // One count per action, summing to the episode's agent steps.
    ASSERT_EQ(r.action_counts.size(), 12u);
    int steps = 0;
    for (int c : r.action_counts) steps += c;
    EXPECT_EQ(steps, r.length);
    negative |= r.episode_return < 0;
  }
  // The untrained car crawls: a negative return that the paper protocol
  // (end_on_negative_return) would have cut short.
  EXPECT_TRUE(negative);
}

TEST_F(EvaluatorTest, CalibrationScoresEveryActionOfStatesAtTheInterval) {
  const EvalResult r = Run(SmallOptions());
  // Episodes 0 and 1 last 30 agent steps: states at steps 10 and 20.
  ASSERT_EQ(r.calibration.size(), 2u * 2u * 12u);
  for (size_t i = 0; i < r.calibration.size(); ++i) {
    const CalibrationSample& s = r.calibration[i];
    EXPECT_EQ(s.episode, static_cast<int>(i / 24));
    EXPECT_EQ(s.step, 10 * static_cast<int>(1 + (i / 12) % 2));
    EXPECT_EQ(s.action, static_cast<int>(i % 12));
    EXPECT_EQ(s.rollouts, 2);
    ASSERT_TRUE(s.p_learning.has_value());
    EXPECT_GE(*s.p_learning, 0.0);
    EXPECT_LE(*s.p_learning, 1.0);
    EXPECT_GE(s.p_introspection_normalized, 0.0);
    EXPECT_LE(s.p_introspection_normalized, 1.0);
    EXPECT_LE(s.wilson_low, s.p_monte_carlo() + 1e-12);
    EXPECT_GE(s.wilson_high, s.p_monte_carlo() - 1e-12);
    // A 6-step horizon cannot finish a lap.
    EXPECT_EQ(s.rollouts_finished, 0);
  }
  int greedy = 0;
  for (const CalibrationSample& s : r.calibration) greedy += s.greedy;
  EXPECT_EQ(greedy, 4);  // one per state
  EXPECT_GT(r.rollout_agent_steps, 0u);

  std::vector<MethodScore> all = ScoreCalibration(r.calibration, false);
  ASSERT_EQ(all.size(), 4u);
  // First the base-rate reference: every target is 0, so it scores 0.
  EXPECT_EQ(all[0].method, "base_rate");
  EXPECT_EQ(all[0].brier, 0.0);
  all.erase(all.begin());
  EXPECT_EQ(all[0].method, "learning");
  EXPECT_EQ(all[0].n, 48);
  EXPECT_EQ(ScoreCalibration(r.calibration, true)[1].n, 4);
  // Every target is 0, so the Brier score is the mean squared prediction.
  double sq = 0;
  for (const CalibrationSample& s : r.calibration) {
    sq += *s.p_learning * *s.p_learning;
  }
  EXPECT_NEAR(all[0].brier, sq / 48, 1e-12);
  EXPECT_FALSE(all[0].pearson.has_value());  // constant target

  // Maps fitted on these samples: every calibrated method predicts the
  // observed 0 and scores 0, and is reported beside its raw score.
  proto::CalibrationFile file;
  ASSERT_TRUE(FitCalibration(r.calibration, false, 0, &file).ok());
  auto maps = explainer::CalibrationSet::FromProto(file);
  ASSERT_TRUE(maps.ok()) << maps.status();
  const std::vector<MethodScore> with =
      ScoreCalibration(r.calibration, false, &*maps);
  ASSERT_EQ(with.size(), 7u);  // base rate + 3 methods x (raw, calibrated)
  EXPECT_EQ(with[2].method, "learning_calibrated");
  EXPECT_EQ(with[2].brier, 0.0);
  EXPECT_EQ(with[2].ece, 0.0);
}

TEST_F(EvaluatorTest, RejectsBadOptionsAndAMismatchedCheckpoint) {
  EvalOptions o = SmallOptions();
  o.calibration_episodes = 5;  // more than episodes
  EXPECT_EQ(RunEvaluation(*config_, weights_->weights, o).status().code(),
            StatusCode::kInvalidArgument);
  o = SmallOptions();
  o.workers = 0;
  EXPECT_EQ(RunEvaluation(*config_, weights_->weights, o).status().code(),
            StatusCode::kInvalidArgument);
  o = SmallOptions();
  o.max_frames = 1001;  // beyond the simulator's TimeLimit
  EXPECT_EQ(RunEvaluation(*config_, weights_->weights, o).status().code(),
            StatusCode::kInvalidArgument);

  proto::RunConfig no_p = *config_;
  no_p.mutable_learner()->set_train_p(false);
  StatusOr<CheckpointWeights> w = LoadCheckpointWeights(
      no_p, WriteCheckpoint(*config_, "eval_test_with_p.ckpt"));
  ASSERT_FALSE(w.ok());
  EXPECT_NE(w.status().message().find("learner.train_p=true"),
            std::string::npos)
      << w.status();
  EXPECT_EQ(
      LoadCheckpointWeights(*config_, "/nonexistent/x.ckpt").status().code(),
      StatusCode::kNotFound);
  // A config with another frame stack is refused before any episode runs.
  proto::RunConfig stack4 = *config_;
  stack4.mutable_env()->set_frame_stack(4);
  const StatusOr<CheckpointWeights> w4 = LoadCheckpointWeights(
      stack4, WriteCheckpoint(*config_, "eval_test_stack3.ckpt"));
  ASSERT_EQ(w4.status().code(), StatusCode::kFailedPrecondition);
  EXPECT_NE(w4.status().message().find("states of 3x96x96, 12 actions; the "
                                       "config says 4x96x96"),
            std::string::npos)
      << w4.status();
}

// A run with env.steer's finer set (20 actions): the evaluator steps every
// index, counts the set's own braking actions, and scores all 20.
TEST_F(EvaluatorTest, AFinerSteerSetIsSteppedCountedAndScored) {
  proto::RunConfig config = *config_;
  const std::vector<float> steer = {-1, -0.2f, 0, 0.2f, 1};
  for (float v : steer) config.mutable_env()->add_steer(v);
  config.mutable_env()->set_num_actions(20);
  StatusOr<CheckpointWeights> w = LoadCheckpointWeights(
      config, WriteCheckpoint(config, "eval_test_steer5.ckpt"));
  ASSERT_TRUE(w.ok()) << w.status();
  EvalOptions o = SmallOptions();
  o.epsilon = 1;  // uniform over the 20 actions
  StatusOr<EvalResult> r = RunEvaluation(config, w->weights, o);
  ASSERT_TRUE(r.ok()) << r.status();
  auto set = env::DiscreteActionSet::Create(steer, env::kPaperBrake);
  ASSERT_TRUE(set.ok());
  for (const EpisodeResult& e : r->episodes) {
    ASSERT_EQ(e.action_counts.size(), 20u);
    int braking = 0, beyond_paper = 0, steps = 0;
    for (int a = 0; a < 20; ++a) {
      steps += e.action_counts[a];
      if (set->Brakes(a)) braking += e.action_counts[a];
      if (a >= 12) beyond_paper += e.action_counts[a];
    }
    EXPECT_EQ(steps, e.length);
    EXPECT_EQ(e.braking_steps, braking);
    EXPECT_GT(beyond_paper, 0);
  }
  int max_action = -1;
  for (const CalibrationSample& c : r->calibration) {
    max_action = std::max(max_action, c.action);
  }
  EXPECT_EQ(max_action, 19);
}

TEST(CheckpointRunConfigTest, ReturnsTheRecordedConfigOrSaysItIsMissing) {
  proto::RunConfig config = PaperConfig();
  config.mutable_learner()->set_batch_size(48);
  const std::string old_style = WriteCheckpoint(config, "eval_no_config.ckpt");
  StatusOr<proto::RunConfig> missing = CheckpointRunConfig(old_style);
  EXPECT_EQ(missing.status().code(), StatusCode::kFailedPrecondition);
  EXPECT_NE(missing.status().message().find("--config"), std::string::npos)
      << missing.status();

  const std::string path =
      WriteCheckpoint(config, "eval_with_config.ckpt", /*record_config=*/true);
  StatusOr<proto::RunConfig> recorded = CheckpointRunConfig(path);
  ASSERT_TRUE(recorded.ok()) << recorded.status();
  EXPECT_EQ(recorded->learner().batch_size(), 48u);
  EXPECT_EQ(recorded->SerializeAsString(), config.SerializeAsString());

  EXPECT_EQ(CheckpointRunConfig("/nonexistent/x.ckpt").status().code(),
            StatusCode::kNotFound);
}

}  // namespace
}  // namespace xgdrl::eval
