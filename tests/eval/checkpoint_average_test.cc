// The average of checkpoints: online parameters are the element-wise mean of
// the files' (Q, P and the success network), everything else is the last
// file's; files that disagree on the networks are refused.
#include "eval/checkpoint_average.h"

#include <memory>
#include <string>

#include "gtest/gtest.h"
#include "nn/io/learner_checkpoint_file.h"
#include "nn/io/proto_convert.h"
#include "tests/eval/test_checkpoint.h"
#include "transport/config_loader.h"

namespace xgdrl::eval {
namespace {

proto::RunConfig Config(uint64_t seed) {
  StatusOr<proto::RunConfig> c =
      transport::LoadRunConfigFile("orchestration/configs/paper.textproto");
  EXPECT_TRUE(c.ok()) << c.status();
  c->set_seed(seed);
  proto::SuccessPConfig* s = c->mutable_learner()->mutable_success_p();
  s->set_train(true);
  s->set_time_input(true);
  return *c;
}

Eigen::VectorXf Params(const proto::NnCheckpoint& online) {
  StatusOr<std::unique_ptr<nn::Network>> net =
      nn::NetworkFromProto(online.weights());
  EXPECT_TRUE(net.ok()) << net.status();
  return (*net)->flat_params();
}

nn::LearnerCheckpointFile Read(const std::string& path) {
  StatusOr<nn::LearnerCheckpointFile> f = nn::ReadLearnerCheckpointFile(path);
  EXPECT_TRUE(f.ok()) << f.status();
  return *std::move(f);
}

TEST(AverageCheckpointsTest, OnlineParametersAreTheMeanTheRestIsTheLastFiles) {
  const std::string a = testing::WriteCheckpoint(Config(1), "avg_a.ckpt");
  const std::string b = testing::WriteCheckpoint(Config(2), "avg_b.ckpt");
  const nn::LearnerCheckpointFile fa = Read(a), fb = Read(b);
  ASSERT_TRUE(fa.p && fa.success);
  ASSERT_NE(Params(fa.q.online), Params(fb.q.online));  // seeds differ

  StatusOr<nn::LearnerCheckpointFile> avg = AverageCheckpoints({a, b});
  ASSERT_TRUE(avg.ok()) << avg.status();
  ASSERT_TRUE(avg->p && avg->success);
  const auto expect_mean = [](const proto::NnCheckpoint& got,
                              const proto::NnCheckpoint& x,
                              const proto::NnCheckpoint& y) {
    const Eigen::VectorXf mean = (Params(x) + Params(y)) / 2;
    EXPECT_TRUE(Params(got).isApprox(mean, 1e-6f));
    // The Adam state is the last file's.
    EXPECT_EQ(got.adam().SerializeAsString(), y.adam().SerializeAsString());
  };
  expect_mean(avg->q.online, fa.q.online, fb.q.online);
  expect_mean(avg->p->online, fa.p->online, fb.p->online);
  expect_mean(avg->success->online, fa.success->online, fb.success->online);
  EXPECT_EQ(avg->q.target.SerializeAsString(), fb.q.target.SerializeAsString());
  EXPECT_EQ(avg->header.SerializeAsString(), fb.header.SerializeAsString());

  // Written and read back, and one file is its own average.
  const std::string out = ::testing::TempDir() + "/avg_out.ckpt";
  ASSERT_TRUE(WriteAveragedCheckpoint({a, b}, out).ok());
  EXPECT_EQ(Params(Read(out).q.online), Params(avg->q.online));
  StatusOr<nn::LearnerCheckpointFile> one = AverageCheckpoints({a});
  ASSERT_TRUE(one.ok()) << one.status();
  EXPECT_EQ(Params(one->q.online), Params(fa.q.online));
}

TEST(AverageCheckpointsTest, RefusesFilesThatHoldOtherNetworks) {
  const std::string a = testing::WriteCheckpoint(Config(1), "avg_ref_a.ckpt");
  proto::RunConfig nips = Config(1);
  nips.mutable_learner()->set_q_network(proto::NIPS_NET);
  const std::string larger = testing::WriteCheckpoint(nips, "avg_nips.ckpt");
  proto::RunConfig no_success = Config(1);
  no_success.mutable_learner()->mutable_success_p()->set_train(false);
  const std::string fewer =
      testing::WriteCheckpoint(no_success, "avg_no_s.ckpt");

  EXPECT_EQ(AverageCheckpoints({a, larger}).status().code(),
            StatusCode::kInvalidArgument);
  EXPECT_EQ(AverageCheckpoints({a, fewer}).status().code(),
            StatusCode::kInvalidArgument);
  EXPECT_EQ(AverageCheckpoints({}).status().code(),
            StatusCode::kInvalidArgument);
  EXPECT_EQ(AverageCheckpoints({a, ::testing::TempDir() + "/avg_missing"})
                .status()
                .code(),
            StatusCode::kNotFound);
  const std::string out = ::testing::TempDir() + "/avg_refused.ckpt";
  EXPECT_FALSE(WriteAveragedCheckpoint({a, larger}, out).ok());
  EXPECT_FALSE(nn::ReadLearnerCheckpointFile(out).ok());  // nothing written
}

}  // namespace
}  // namespace xgdrl::eval
