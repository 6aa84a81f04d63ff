// Monte-Carlo ground truth through the service equals a direct rollout
// count written here from the documented contract (explainer/ground_truth.h)
// on an independently rebuilt env (full reset + replay per rollout).
#include "explainer/ground_truth.h"

#include <gtest/gtest.h>

#include <memory>
#include <random>
#include <vector>

#include "actor/agent_env.h"
#include "actor/policy.h"
#include "common/seed.h"
#include "env/action.h"
#include "env/car_racing_env.h"
#include "explainer/client.h"
#include "explainer/episode_restore.h"
#include "nn/io/proto_convert.h"
#include "nn/net_config.h"
#include "proto/nn.pb.h"
#include "tests/explainer/test_util.h"
#include "transport/envelope.h"

namespace xgdrl::explainer {
namespace {

using std::chrono::milliseconds;

proto::EpisodeSnapshot FixedSnapshot() {
  proto::EpisodeSnapshot s;
  s.set_track_seed(3);
  // 40 agent steps: gas, then a little steering.
  for (int i = 0; i < 40; ++i) s.add_actions(i < 30 ? 4 : (i % 2 ? 3 : 5));
  *s.mutable_env() = testing::TestConfig().env();
  s.mutable_env()->set_max_frames(1000);
  return s;
}

struct Direct {
  int finished = 0;
  int64_t steps = 0;
  double ret = 0;
};

// The contract, step by step, from a fresh reset for every rollout.
Direct DirectCount(const proto::EpisodeSnapshot& snapshot,
                   actor::LocalPolicy* policy, int action, int k_rollouts,
                   uint64_t seed, double epsilon, int horizon) {
  auto env = env::CarRacingEnv::Create({});
  XG_CHECK(env.ok());
  Direct d;
  std::vector<float> state(3 * 96 * 96);
  for (int k = 0; k < k_rollouts; ++k) {
    actor::AgentEnv agent(env->get(), snapshot.env());
    XG_CHECK(agent.Reset(snapshot.track_seed()).ok());
    for (uint32_t a : snapshot.actions()) {
      XG_CHECK(agent.Step(*env::DiscreteAction(a)).ok());
    }
    std::mt19937_64 rng(DeriveSeed(seed, {uint64_t(action), uint64_t(k)}));
    int a = action;
    for (int step = 0;; ++step) {
      if (step > 0) {
        const double u = static_cast<double>(rng() >> 11) * 0x1.0p-53;
        if (u < epsilon) {
          a = static_cast<int>(rng() % 12);
        } else {
          (*env)->frames().WriteFloat(state.data());
          a = actor::ArgMax(policy->Q(state.data()));
        }
      }
      auto r = agent.Step(*env::DiscreteAction(a));
      XG_CHECK(r.ok());
      d.ret += r->reward;
      ++d.steps;
      if (r->done()) {
        d.finished += r->lap_finished;
        break;
      }
      if (step + 1 >= horizon) break;
    }
  }
  return d;
}

TEST(GroundTruthTest, ServiceMatchesADirectRolloutCount) {
  const proto::WeightsUpdate weights = testing::MakeWeights(1, 99);
  transport::Context context;
  auto pub = transport::Socket::Create(&context, transport::SocketKind::kPub);
  ASSERT_TRUE(pub.ok());
  ASSERT_TRUE(pub->Bind("tcp://127.0.0.1:*").ok());
  testing::RunningService service(testing::TestConfig(), *pub->LastEndpoint());
  auto client = ExplainClient::Connect(&context, service.endpoint());
  ASSERT_TRUE(client.ok());
  proto::Envelope envelope;
  *envelope.mutable_weights() = weights;
  for (int i = 0; i < 500; ++i) {
    ASSERT_TRUE(pub->Send(transport::EncodeEnvelope(envelope)).ok());
    if ((*client)->GetStatus(milliseconds(5000))->weights_version() == 1) break;
  }

  constexpr int kK = 2, kHorizon = 12;
  constexpr double kEpsilon = 0.3;
  proto::GroundTruthRequest request;
  *request.mutable_state()->mutable_snapshot() = FixedSnapshot();
  request.set_rollouts_per_action(kK);
  request.set_seed(1234);
  request.set_epsilon(kEpsilon);
  request.set_horizon_steps(kHorizon);
  auto gt = (*client)->GroundTruth(request, milliseconds(120000));
  ASSERT_TRUE(gt.ok()) << gt.status() << service.log();
  ASSERT_EQ(gt->actions_size(), 12);
  EXPECT_EQ(gt->start_step(), 40u);
  EXPECT_EQ(gt->weights_version(), 1u);

  actor::LocalPolicy policy(3 * 96 * 96, 12);
  ASSERT_TRUE(policy.Install(weights).ok());
  for (int a : {0, 4, 7, 11}) {
    const proto::ActionGroundTruth& got = gt->actions(a);
    const Direct d =
        DirectCount(FixedSnapshot(), &policy, a, kK, 1234, kEpsilon, kHorizon);
    EXPECT_EQ(got.rollouts(), static_cast<uint32_t>(kK));
    EXPECT_EQ(got.lap_finished(), static_cast<uint32_t>(d.finished)) << a;
    EXPECT_DOUBLE_EQ(got.mean_steps(), double(d.steps) / kK) << a;
    EXPECT_NEAR(got.mean_return(), d.ret / kK, 1e-9) << a;
    EXPECT_DOUBLE_EQ(got.p_monte_carlo(), double(d.finished) / kK);
    EXPECT_LE(got.wilson_low(), got.p_monte_carlo());
    EXPECT_GE(got.wilson_high(), got.p_monte_carlo());
  }
  // Both estimates sit next to the count.
  EXPECT_EQ(gt->explanation().actions_size(), 12);
  EXPECT_NE(gt->text().find("Wilson"), std::string::npos);
  // The same seed gives the same answer.
  auto again = (*client)->GroundTruth(request, milliseconds(120000));
  ASSERT_TRUE(again.ok());
  for (int a = 0; a < 12; ++a) {
    EXPECT_EQ(again->actions(a).mean_return(), gt->actions(a).mean_return());
  }
}

TEST(GroundTruthTest, RestoredEpisodeMatchesTheReplayedState) {
  auto env = env::CarRacingEnv::Create({});
  ASSERT_TRUE(env.ok());
  const proto::EpisodeSnapshot snapshot = FixedSnapshot();
  auto restored = RestoredEpisode::Restore(snapshot, {}, env->get());
  ASSERT_TRUE(restored.ok()) << restored.status();
  EXPECT_EQ(restored->agent_steps(), 40);
  EXPECT_EQ(restored->remaining_agent_steps(), (1000 - 120) / 3 + 1);
  // A second env, stepped by hand, sees the same frames and return.
  auto other = env::CarRacingEnv::Create({});
  ASSERT_TRUE(other.ok());
  actor::AgentEnv agent(other->get(), snapshot.env());
  ASSERT_TRUE(agent.Reset(3).ok());
  for (uint32_t a : snapshot.actions()) {
    ASSERT_TRUE(agent.Step(*env::DiscreteAction(a)).ok());
  }
  std::vector<uint8_t> pixels((*other)->frames().size());
  (*other)->frames().WriteUint8(pixels.data());
  EXPECT_EQ(pixels, restored->pixels());
  EXPECT_DOUBLE_EQ(agent.episode_return(), restored->running_return());

  // Bad snapshots are refused.
  proto::EpisodeSnapshot bad = snapshot;
  bad.add_actions(12);
  EXPECT_EQ(RestoredEpisode::Restore(bad, {}, env->get()).status().code(),
            StatusCode::kInvalidArgument);
  bad = snapshot;
  bad.clear_track_seed();
  EXPECT_EQ(RestoredEpisode::Restore(bad, {}, env->get()).status().code(),
            StatusCode::kInvalidArgument);
  bad = snapshot;
  bad.set_track_file("/nonexistent/track.json");
  EXPECT_FALSE(RestoredEpisode::Restore(bad, {}, env->get()).ok());
}

// Lockstep rollouts on any number of envs give bitwise the sequential
// (batch-1) result: each rollout depends on (seed, action, index) only, and
// the envs end at the start state.
TEST(GroundTruthTest, LockstepEqualsSequentialWhateverTheWidth) {
  constexpr int kEnvs = 5;
  std::vector<std::unique_ptr<env::CarRacingEnv>> envs;
  std::vector<RestoredEpisode> restored;
  restored.reserve(kEnvs);
  for (int i = 0; i < kEnvs; ++i) {
    auto env = env::CarRacingEnv::Create({});
    ASSERT_TRUE(env.ok());
    envs.push_back(std::move(env).value());
    auto r = RestoredEpisode::Restore(FixedSnapshot(), {}, envs.back().get());
    ASSERT_TRUE(r.ok()) << r.status();
    restored.push_back(std::move(r).value());
  }
  const proto::WeightsUpdate weights = testing::MakeWeights(1, 7);
  actor::LocalPolicy policy(3 * 96 * 96, 12);
  ASSERT_TRUE(policy.Install(weights).ok());
  proto::NnWeights net_proto;
  ASSERT_TRUE(net_proto.ParseFromString(weights.network()));
  auto q = nn::NetworkFromProto(net_proto);
  ASSERT_TRUE(q.ok());

  GroundTruthOptions o;
  o.rollouts_per_action = 3;
  o.seed = 77;
  o.epsilon = 0.3;
  o.horizon_steps = 15;
  auto sequential = RunGroundTruth(&restored[0], &policy, o);
  ASSERT_TRUE(sequential.ok()) << sequential.status();
  int64_t steps = 0;
  for (const ActionOutcome& a : sequential->actions) steps += a.sum_steps;
  EXPECT_EQ(sequential->agent_steps, static_cast<uint64_t>(steps));

  for (int width : {1, 2, kEnvs}) {
    std::vector<RestoredEpisode*> starts;
    for (int i = 0; i < width; ++i) starts.push_back(&restored[i]);
    auto lockstep = RunGroundTruthLockstep(starts, q->get(), o);
    ASSERT_TRUE(lockstep.ok()) << lockstep.status();
    EXPECT_EQ(lockstep->agent_steps, sequential->agent_steps) << width;
    ASSERT_EQ(lockstep->actions.size(), 12u);
    for (int a = 0; a < 12; ++a) {
      const ActionOutcome& x = lockstep->actions[a];
      const ActionOutcome& y = sequential->actions[a];
      EXPECT_EQ(x.rollouts, 3);
      EXPECT_EQ(x.lap_finished, y.lap_finished) << width << " " << a;
      EXPECT_EQ(x.cut_by_horizon, y.cut_by_horizon) << width << " " << a;
      EXPECT_EQ(x.sum_steps, y.sum_steps) << width << " " << a;
      EXPECT_EQ(x.sum_return, y.sum_return) << width << " " << a;
    }
  }
  for (int i = 0; i < kEnvs; ++i) {
    std::vector<uint8_t> pixels(envs[i]->frames().size());
    envs[i]->frames().WriteUint8(pixels.data());
    EXPECT_EQ(pixels, restored[i].pixels()) << i;
  }

  // A network that does not fit the state is refused.
  auto q12 = nn::Network::Create(nn::PaperQConfig(), 1);
  ASSERT_TRUE(q12.ok());
  o.num_actions = 5;
  EXPECT_EQ(
      RunGroundTruthLockstep({&restored[0]}, q12->get(), o).status().code(),
      StatusCode::kInvalidArgument);
}

TEST(GroundTruthTest, OverBudgetIsRefusedUpFront) {
  auto env = env::CarRacingEnv::Create({});
  ASSERT_TRUE(env.ok());
  auto restored = RestoredEpisode::Restore(FixedSnapshot(), {}, env->get());
  ASSERT_TRUE(restored.ok());
  actor::LocalPolicy policy(3 * 96 * 96, 12);
  ASSERT_TRUE(policy.Install(testing::MakeWeights(1, 1)).ok());
  GroundTruthOptions o;
  o.rollouts_per_action = 64;
  o.max_agent_steps = 1000;
  auto r = RunGroundTruth(&*restored, &policy, o);
  EXPECT_EQ(r.status().code(), StatusCode::kOutOfRange);
  EXPECT_NE(r.status().message().find("budget"), std::string::npos);
}

}  // namespace
}  // namespace xgdrl::explainer
