// The Q ensemble of checkpoints: the first file as it is with the others'
// online Q-networks as members, stored and read back, and a policy built
// from it acting on the mean of the members' Q-values.
#include "eval/checkpoint_ensemble.h"

#include <memory>
#include <random>
#include <string>
#include <vector>

#include "agent/policy.h"
#include "eval/checkpoint_average.h"
#include "eval/checkpoint_weights.h"
#include "gtest/gtest.h"
#include "nn/io/learner_checkpoint_file.h"
#include "tests/eval/test_checkpoint.h"
#include "transport/config_loader.h"

namespace xgdrl::eval {
namespace {

proto::RunConfig Config(uint64_t seed) {
  StatusOr<proto::RunConfig> c =
      transport::LoadRunConfigFile("orchestration/configs/paper.textproto");
  EXPECT_TRUE(c.ok()) << c.status();
  c->set_seed(seed);
  return *c;
}

nn::LearnerCheckpointFile Read(const std::string& path) {
  StatusOr<nn::LearnerCheckpointFile> f = nn::ReadLearnerCheckpointFile(path);
  EXPECT_TRUE(f.ok()) << f.status();
  return *std::move(f);
}

// The Q-values a policy of `path` gives `state`.
std::vector<float> PolicyQ(const std::string& path,
                           const std::vector<float>& state, int* networks) {
  const proto::RunConfig config = Config(1);
  StatusOr<CheckpointWeights> w = LoadCheckpointWeights(config, path);
  EXPECT_TRUE(w.ok()) << w.status();
  agent::LocalPolicy policy(transport::StateSpecOf(config));
  StatusOr<bool> installed = policy.Install(w->weights);
  EXPECT_TRUE(installed.ok() && *installed) << installed.status();
  if (networks != nullptr) *networks = policy.q_networks();
  return policy.Q(state.data());
}

TEST(EnsembleCheckpointsTest, TheFirstFileWithTheOthersQAsMembers) {
  const std::string a = testing::WriteCheckpoint(Config(1), "ens_a.ckpt");
  const std::string b = testing::WriteCheckpoint(Config(2), "ens_b.ckpt");
  const std::string c = testing::WriteCheckpoint(Config(3), "ens_c.ckpt");
  const nn::LearnerCheckpointFile fa = Read(a), fb = Read(b), fc = Read(c);

  const std::string out = ::testing::TempDir() + "/ens_out.ckpt";
  ASSERT_TRUE(WriteEnsembleCheckpoint({a, b, c}, out).ok());
  const nn::LearnerCheckpointFile e = Read(out);
  EXPECT_EQ(e.header.q_ensemble_members(), 2u);
  EXPECT_EQ(e.q.online.SerializeAsString(), fa.q.online.SerializeAsString());
  EXPECT_EQ(e.q.target.SerializeAsString(), fa.q.target.SerializeAsString());
  ASSERT_TRUE(e.p.has_value());
  EXPECT_EQ(e.p->online.SerializeAsString(), fa.p->online.SerializeAsString());
  ASSERT_EQ(e.q_ensemble.size(), 2u);
  EXPECT_EQ(e.q_ensemble[0].SerializeAsString(),
            fb.q.online.weights().SerializeAsString());
  EXPECT_EQ(e.q_ensemble[1].SerializeAsString(),
            fc.q.online.weights().SerializeAsString());

  // The policy acts on the mean of the three Q's.
  std::mt19937 rng(5);
  std::uniform_real_distribution<float> u(0, 1);
  std::vector<float> state(transport::StateSpecOf(Config(1)).input_size());
  for (float& x : state) x = u(rng);
  int networks = 0;
  const std::vector<float> q = PolicyQ(out, state, &networks);
  EXPECT_EQ(networks, 3);
  const std::vector<float> qa = PolicyQ(a, state, &networks);
  EXPECT_EQ(networks, 1);
  const std::vector<float> qb = PolicyQ(b, state, nullptr);
  const std::vector<float> qc = PolicyQ(c, state, nullptr);
  ASSERT_EQ(q.size(), qa.size());
  for (size_t i = 0; i < q.size(); ++i) {
    EXPECT_NEAR(q[i], (qa[i] + qb[i] + qc[i]) / 3, 1e-5f) << i;
  }
  EXPECT_NE(q, qa);

  // A member's own ensemble is not carried over, nor into an average.
  StatusOr<nn::LearnerCheckpointFile> nested = EnsembleCheckpoints({out, a});
  ASSERT_TRUE(nested.ok()) << nested.status();
  EXPECT_EQ(nested->q_ensemble.size(), 1u);
  StatusOr<nn::LearnerCheckpointFile> averaged = AverageCheckpoints({a, out});
  ASSERT_TRUE(averaged.ok()) << averaged.status();
  EXPECT_TRUE(averaged->q_ensemble.empty());
}

TEST(EnsembleCheckpointsTest, RefusesAnotherArchitectureAndWritesNothing) {
  const std::string a = testing::WriteCheckpoint(Config(1), "ens_ref_a.ckpt");
  proto::RunConfig nips = Config(1);
  nips.mutable_learner()->set_q_network(proto::NIPS_NET);
  const std::string larger = testing::WriteCheckpoint(nips, "ens_nips.ckpt");
  EXPECT_EQ(EnsembleCheckpoints({a, larger}).status().code(),
            StatusCode::kInvalidArgument);
  EXPECT_EQ(EnsembleCheckpoints({}).status().code(),
            StatusCode::kInvalidArgument);
  EXPECT_EQ(EnsembleCheckpoints({a, ::testing::TempDir() + "/ens_missing"})
                .status()
                .code(),
            StatusCode::kNotFound);
  const std::string out = ::testing::TempDir() + "/ens_refused.ckpt";
  EXPECT_FALSE(WriteEnsembleCheckpoint({a, larger}, out).ok());
  EXPECT_FALSE(nn::ReadLearnerCheckpointFile(out).ok());
}

// A member that does not take the config's states is refused by the policy,
// which keeps the networks it had.
TEST(EnsembleCheckpointsTest, APolicyRefusesAMemberOfAnotherStateShape) {
  const std::string a = testing::WriteCheckpoint(Config(1), "ens_shape.ckpt");
  const proto::RunConfig config = Config(1);
  StatusOr<CheckpointWeights> w = LoadCheckpointWeights(config, a);
  ASSERT_TRUE(w.ok()) << w.status();
  proto::RunConfig stack4 = Config(1);
  stack4.mutable_env()->set_frame_stack(4);
  const std::string other = testing::WriteCheckpoint(stack4, "ens_s4.ckpt");
  proto::WeightsUpdate bad = w->weights;
  bad.set_version(w->weights.version() + 1);
  bad.add_q_ensemble(Read(other).q.online.weights().SerializeAsString());
  agent::LocalPolicy policy(transport::StateSpecOf(config));
  ASSERT_TRUE(policy.Install(w->weights).ok());
  EXPECT_EQ(policy.Install(bad).status().code(),
            StatusCode::kFailedPrecondition);
  EXPECT_EQ(policy.q_networks(), 1);
  EXPECT_EQ(policy.version(), w->weights.version());
}

}  // namespace
}  // namespace xgdrl::eval
