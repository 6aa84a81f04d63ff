// The Q ensemble of checkpoints: the first file as it is with the others'
// online Q-networks as members, stored and read back, and a policy built
// from it acting on the mean of the members' Q-values.
#include "eval/checkpoint_ensemble.h"

#include <google/protobuf/io/coded_stream.h>
#include <google/protobuf/io/zero_copy_stream_impl_lite.h>
#include <google/protobuf/util/delimited_message_util.h>

#include <filesystem>
#include <fstream>
#include <functional>
#include <iterator>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "agent/policy.h"
#include "common/atomic_file.h"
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

// Rewrites the header of the learner checkpoint at `path` with `edit`,
// keeping the rest of the payload and re-framing it (size, CRC): files the
// writer would never produce.
void EditHeader(
    const std::string& path,
    const std::function<void(proto::LearnerCheckpointHeader*)>& edit) {
  std::ifstream in(path, std::ios::binary);
  const std::string file((std::istreambuf_iterator<char>(in)),
                         std::istreambuf_iterator<char>());
  const std::string payload = file.substr(20);
  google::protobuf::io::ArrayInputStream stream(
      payload.data(), static_cast<int>(payload.size()));
  proto::LearnerCheckpointHeader header;
  ASSERT_TRUE(google::protobuf::util::ParseDelimitedFromZeroCopyStream(
      &header, &stream, nullptr));
  const std::string rest = payload.substr(stream.ByteCount());
  edit(&header);
  std::string out_payload;
  {
    google::protobuf::io::StringOutputStream out(&out_payload);
    ASSERT_TRUE(google::protobuf::util::SerializeDelimitedToZeroCopyStream(
        header, &out));
  }
  out_payload += rest;
  std::string bytes = file.substr(0, 8);
  for (int i = 0; i < 8; ++i) {
    bytes.push_back(static_cast<char>(uint64_t{out_payload.size()} >> (8 * i)));
  }
  const uint32_t crc = Crc32(out_payload.data(), out_payload.size());
  for (int i = 0; i < 4; ++i)
    bytes.push_back(static_cast<char>(crc >> (8 * i)));
  std::ofstream(path, std::ios::binary | std::ios::trunc)
      << bytes + out_payload;
}

// The file format: an ensemble is format 2 and a plain file format 1; a
// header that disagrees with its members, too many members or an empty one
// are DataLoss, and the writer refuses more than kMaxQEnsembleMembers.
TEST(EnsembleCheckpointsTest, TheFileFormatBoundsItsMembers) {
  const std::string a = testing::WriteCheckpoint(Config(1), "ens_fmt_a.ckpt");
  EXPECT_EQ(Read(a).header.format_version(), nn::kLearnerCheckpointFormat);
  const std::string ens = ::testing::TempDir() + "/ens_fmt.ckpt";
  ASSERT_TRUE(WriteEnsembleCheckpoint({a, a}, ens).ok());
  EXPECT_EQ(Read(ens).header.format_version(),
            nn::kLearnerCheckpointFormatEnsemble);

  const std::string bad = ::testing::TempDir() + "/ens_fmt_bad.ckpt";
  for (const auto& edit :
       std::vector<std::function<void(proto::LearnerCheckpointHeader*)>>{
           [](auto* h) { h->set_format_version(1); },  // members in format 1
           [](auto* h) { h->set_q_ensemble_members(0); },  // none in format 2
           [](auto* h) { h->set_q_ensemble_members(1000000000); },
           [](auto* h) { h->set_q_ensemble_members(2); }}) {  // one missing
    std::filesystem::copy_file(
        ens, bad, std::filesystem::copy_options::overwrite_existing);
    EditHeader(bad, edit);
    EXPECT_EQ(nn::ReadLearnerCheckpointFile(bad).status().code(),
              StatusCode::kDataLoss);
  }
  nn::LearnerCheckpointFile file = Read(a);
  file.q_ensemble.assign(nn::kMaxQEnsembleMembers + 1, file.q.online.weights());
  EXPECT_EQ(nn::WriteLearnerCheckpointFile(bad, file).code(),
            StatusCode::kInvalidArgument);
  file.q_ensemble.assign(1, proto::NnWeights());  // no architecture
  ASSERT_TRUE(nn::WriteLearnerCheckpointFile(bad, file).ok());
  EXPECT_EQ(nn::ReadLearnerCheckpointFile(bad).status().code(),
            StatusCode::kDataLoss);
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
