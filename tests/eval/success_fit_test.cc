// The success network's refit on Monte-Carlo labels: the trainer learns a
// label its inputs carry and keeps the checkpoint's network when no epoch
// beats it on the held-out episodes; the refit of a real checkpoint records
// one example per stride of every episode and changes nothing but the
// success network, the same for any worker count.
#include "eval/success_fit.h"

#include <fstream>
#include <random>
#include <sstream>
#include <string>

#include "eval/checkpoint_weights.h"
#include "eval/evaluator.h"
#include "gtest/gtest.h"
#include "nn/io/learner_checkpoint_file.h"
#include "nn/io/proto_convert.h"
#include "nn/net_config.h"
#include "tests/eval/test_checkpoint.h"
#include "transport/config_loader.h"

namespace xgdrl::eval {
namespace {

nn::NetConfig TinySuccessNet() {
  nn::NetConfig c;
  c.in_channels = 1;
  c.in_size = 8;
  c.convs = {{2, 3, 1, false}};
  c.hidden = 8;
  c.extra_inputs = 2;
  c.extras_to_head = true;
  c.num_actions = 3;
  c.head = nn::HeadKind::kSigmoid;
  return c;
}

// `episodes` episodes of 10 examples each: one image, random time and lap,
// random actions; label(time, lap, episode) decides the label.
template <typename Label>
SuccessExamples Synthetic(int episodes, Label label) {
  SuccessExamples ex;
  ex.state_size = 64;
  ex.extra_inputs = 2;
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<float> u(0, 1);
  for (int e = 0; e < episodes; ++e) {
    for (int k = 0; k < 10; ++k) {
      // One image for all: only the side values tell the examples apart.
      for (int p = 0; p < 64; ++p) ex.pixels.push_back(p * 4);
      const float time = u(rng), lap = u(rng);
      ex.extras.push_back(time);
      ex.extras.push_back(lap);
      ex.actions.push_back(static_cast<int32_t>(rng() % 3));
      ex.labels.push_back(label(time, lap, e));
      ex.episodes.push_back(e);
    }
  }
  return ex;
}

std::unique_ptr<nn::Network> TinyNetwork() {
  StatusOr<std::unique_ptr<nn::Network>> net =
      nn::Network::Create(TinySuccessNet(), 3);
  EXPECT_TRUE(net.ok()) << net.status();
  return std::move(*net);
}

TEST(TrainSuccessNetworkTest, LearnsALabelTheTimeInputCarries) {
  const SuccessExamples ex =
      Synthetic(40, [](float time, float, int) { return time > 0.5f; });
  SuccessFitOptions o;
  o.epochs = 60;
  o.minibatch = 16;
  o.learning_rate = 1e-2;
  o.holdout_fraction = 0.25;  // episodes 30..39
  std::unique_ptr<nn::Network> net = TinyNetwork();
  SuccessFitReport report;
  ASSERT_TRUE(TrainSuccessNetwork(ex, o, net.get(), &report).ok());
  EXPECT_EQ(report.train_examples, 300);
  EXPECT_EQ(report.holdout_examples, 100);
  ASSERT_EQ(report.epochs.size(), 61u);
  EXPECT_EQ(report.epochs[0].train_loss, 0.0);  // before training
  EXPECT_GT(report.epoch_kept, 0);
  // A held-out Brier score far below the base rate's (about 0.25).
  EXPECT_LT(report.epochs[report.epoch_kept].holdout_brier, 0.06)
      << "kept epoch " << report.epoch_kept;
  EXPECT_GT(report.epochs[0].holdout_brier, 0.15);

  // Seeds in, same parameters out.
  std::unique_ptr<nn::Network> again = TinyNetwork();
  SuccessFitReport report2;
  ASSERT_TRUE(TrainSuccessNetwork(ex, o, again.get(), &report2).ok());
  EXPECT_TRUE(net->flat_params() == again->flat_params());
}

TEST(TrainSuccessNetworkTest, KeepsTheGivenNetworkWhenNoEpochBeatsIt) {
  // Training episodes all succeed, held-out ones all fail: every epoch
  // raises the held-out loss.
  const SuccessExamples ex =
      Synthetic(8, [](float, float, int e) { return e < 6 ? 1.0f : 0.0f; });
  SuccessFitOptions o;
  o.epochs = 3;
  o.learning_rate = 1e-2;
  o.holdout_fraction = 0.25;
  std::unique_ptr<nn::Network> net = TinyNetwork();
  const nn::VectorT<float> before = net->flat_params();
  SuccessFitReport report;
  ASSERT_TRUE(TrainSuccessNetwork(ex, o, net.get(), &report).ok());
  EXPECT_EQ(report.epoch_kept, 0);
  EXPECT_GT(report.epochs[1].holdout_bce, report.epochs[0].holdout_bce);
  EXPECT_TRUE(net->flat_params() == before);
}

TEST(TrainSuccessNetworkTest, HoldsOutFloorOfTheFractionAndAtLeastOne) {
  const auto label = [](float, float, int) { return 1.0f; };
  SuccessFitOptions o;
  o.epochs = 0;
  std::unique_ptr<nn::Network> net = TinyNetwork();
  SuccessFitReport report;
  // 20 x 0.7 is 13.999... in floating point: still 14 episodes held out.
  o.holdout_fraction = 0.7;
  ASSERT_TRUE(
      TrainSuccessNetwork(Synthetic(20, label), o, net.get(), &report).ok());
  EXPECT_EQ(report.holdout_examples, 140);
  // 6 x 0.15 rounds down to 0: one episode is held out all the same.
  o.holdout_fraction = 0.15;
  ASSERT_TRUE(
      TrainSuccessNetwork(Synthetic(6, label), o, net.get(), &report).ok());
  EXPECT_EQ(report.holdout_examples, 10);
  // None held out only when asked; a holdout of everything is refused.
  o.holdout_fraction = 0;
  ASSERT_TRUE(
      TrainSuccessNetwork(Synthetic(6, label), o, net.get(), &report).ok());
  EXPECT_EQ(report.holdout_examples, 0);
  o.holdout_fraction = 0.5;
  EXPECT_EQ(
      TrainSuccessNetwork(Synthetic(1, label), o, net.get(), &report).code(),
      StatusCode::kInvalidArgument);
}

TEST(TrainSuccessNetworkTest, RejectsExamplesThatDoNotFitTheNetwork) {
  SuccessExamples ex = Synthetic(2, [](float, float, int) { return 1.0f; });
  std::unique_ptr<nn::Network> net = TinyNetwork();
  SuccessFitReport report;
  SuccessFitOptions o;
  ex.extra_inputs = 1;
  EXPECT_EQ(TrainSuccessNetwork(ex, o, net.get(), &report).code(),
            StatusCode::kInvalidArgument);
  ex = Synthetic(2, [](float, float, int) { return 1.0f; });
  ex.actions[3] = 3;  // three actions
  EXPECT_EQ(TrainSuccessNetwork(ex, o, net.get(), &report).code(),
            StatusCode::kInvalidArgument);
  ex = Synthetic(2, [](float, float, int) { return 1.0f; });
  o.minibatch = 0;
  EXPECT_EQ(TrainSuccessNetwork(ex, o, net.get(), &report).code(),
            StatusCode::kInvalidArgument);
}

proto::RunConfig ConfigWithSuccessNetwork() {
  StatusOr<proto::RunConfig> c =
      transport::LoadRunConfigFile("orchestration/configs/paper.textproto");
  EXPECT_TRUE(c.ok()) << c.status();
  proto::SuccessPConfig* s = c->mutable_learner()->mutable_success_p();
  s->set_train(true);
  s->set_time_input(true);
  s->set_lap_input(true);
  s->set_side_inputs_to_head(true);
  return *c;
}

std::string ReadBytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

TEST(RefitSuccessCheckpointTest, ChangesOnlyTheSuccessNetworkForAnyWorkers) {
  const proto::RunConfig config = ConfigWithSuccessNetwork();
  const std::string in = testing::WriteCheckpoint(config, "refit_in.ckpt");
  SuccessFitOptions o;
  o.episodes = 4;
  o.seed_base = 3000000;
  o.policy_epsilon = 0.5;
  o.max_frames = 60;
  o.stride = 5;
  o.epochs = 2;
  o.learning_rate = 1e-3;
  o.holdout_fraction = 0.25;
  o.workers = 1;
  const std::string out1 = ::testing::TempDir() + "/refit_out1.ckpt";
  StatusOr<SuccessFitReport> r1 = RefitSuccessCheckpoint(config, in, out1, o);
  ASSERT_TRUE(r1.ok()) << r1.status();
  o.workers = 2;
  const std::string out2 = ::testing::TempDir() + "/refit_out2.ckpt";
  StatusOr<SuccessFitReport> r2 = RefitSuccessCheckpoint(config, in, out2, o);
  ASSERT_TRUE(r2.ok()) << r2.status();
  EXPECT_EQ(ReadBytes(out1), ReadBytes(out2));

  // One example at steps 0, 5, 10 ... of each episode (the episodes'
  // lengths from the evaluator on the same seeds and epsilon).
  StatusOr<CheckpointWeights> w = LoadCheckpointWeights(config, in);
  ASSERT_TRUE(w.ok()) << w.status();
  EvalOptions eo;
  eo.episodes = o.episodes;
  eo.seed_base = o.seed_base;
  eo.epsilon = o.policy_epsilon;
  eo.max_frames = o.max_frames;
  StatusOr<EvalResult> episodes = RunEvaluation(config, w->weights, eo);
  ASSERT_TRUE(episodes.ok()) << episodes.status();
  int train = 0, holdout = 0;
  for (const EpisodeResult& e : episodes->episodes) {
    (e.episode < 3 ? train : holdout) += (e.length + o.stride - 1) / o.stride;
  }
  EXPECT_EQ(r1->train_examples, train);
  EXPECT_EQ(r1->holdout_examples, holdout);
  EXPECT_EQ(r1->train_label_mean, 0.0);  // 60 frames finish no lap

  StatusOr<nn::LearnerCheckpointFile> a = nn::ReadLearnerCheckpointFile(in);
  StatusOr<nn::LearnerCheckpointFile> b = nn::ReadLearnerCheckpointFile(out1);
  ASSERT_TRUE(a.ok() && b.ok());
  EXPECT_EQ(a->q.online.SerializeAsString(), b->q.online.SerializeAsString());
  EXPECT_EQ(a->q.target.SerializeAsString(), b->q.target.SerializeAsString());
  EXPECT_EQ(a->p->online.SerializeAsString(), b->p->online.SerializeAsString());
  EXPECT_EQ(a->p->target.SerializeAsString(), b->p->target.SerializeAsString());
  ASSERT_TRUE(b->success.has_value());
  // Every label is 0: each epoch lowers the held-out loss.
  ASSERT_GT(r1->epoch_kept, 0);
  EXPECT_NE(a->success->online.weights().SerializeAsString(),
            b->success->online.weights().SerializeAsString());
  // The learner's Adam state of S is kept.
  EXPECT_EQ(a->success->online.adam().SerializeAsString(),
            b->success->online.adam().SerializeAsString());
  // The target is the refitted online network.
  EXPECT_EQ(b->success->online.weights().SerializeAsString(),
            b->success->target.SerializeAsString());
  EXPECT_EQ(b->header.learner_step(), a->header.learner_step());
  const proto::SuccessFitRecord& rec = b->header.success_fit();
  EXPECT_EQ(rec.episodes(), 4u);
  EXPECT_EQ(rec.seed_base(), 3000000u);
  EXPECT_EQ(rec.policy_epsilon(), 0.5);
  EXPECT_EQ(rec.train_examples(), static_cast<uint32_t>(train));
  EXPECT_EQ(rec.epoch_kept(), static_cast<uint32_t>(r1->epoch_kept));
  // The refitted checkpoint loads as an agent's weights.
  EXPECT_TRUE(LoadCheckpointWeights(config, out1).ok());
}

TEST(RefitSuccessCheckpointTest, RefusesACheckpointWithoutASuccessNetwork) {
  StatusOr<proto::RunConfig> paper =
      transport::LoadRunConfigFile("orchestration/configs/paper.textproto");
  ASSERT_TRUE(paper.ok());
  const std::string in = testing::WriteCheckpoint(*paper, "refit_no_s.ckpt");
  SuccessFitOptions o;
  o.episodes = 1;
  const StatusOr<SuccessFitReport> r = RefitSuccessCheckpoint(
      *paper, in, ::testing::TempDir() + "/refit_never.ckpt", o);
  EXPECT_EQ(r.status().code(), StatusCode::kFailedPrecondition);
  EXPECT_NE(r.status().message().find("no success network"), std::string::npos)
      << r.status();
  o.stride = 0;
  EXPECT_EQ(
      RefitSuccessCheckpoint(*paper, in, "/tmp/x.ckpt", o).status().code(),
      StatusCode::kInvalidArgument);
}

}  // namespace
}  // namespace xgdrl::eval

namespace xgdrl::eval {
namespace {

// The examples are the evaluator's states: at step t of an episode, the
// success network on an example row gives what xgdrl-eval scores at the
// restored state of step t (same pixels, time left and lap left).
TEST(CollectSuccessExamplesTest, RowsAreTheEvaluatorsStatesAtEachStride) {
  const proto::RunConfig config = ConfigWithSuccessNetwork();
  const std::string path = testing::WriteCheckpoint(config, "collect.ckpt");
  StatusOr<CheckpointWeights> w = LoadCheckpointWeights(config, path);
  ASSERT_TRUE(w.ok()) << w.status();
  SuccessFitOptions so;
  so.episodes = 2;
  so.seed_base = 40;
  so.policy_epsilon = 0.3;
  so.max_frames = 90;
  so.stride = 10;
  StatusOr<SuccessExamples> ex =
      CollectSuccessExamples(config, w->weights, 2, so);
  ASSERT_TRUE(ex.ok()) << ex.status();

  EvalOptions eo;
  eo.episodes = 2;
  eo.seed_base = 40;
  eo.epsilon = 0.3;
  eo.max_frames = 90;
  eo.calibration_episodes = 2;
  eo.calibration_interval = 10;
  eo.rollouts_per_action = 1;
  eo.horizon_steps = 1;
  eo.calibration_greedy_only = true;
  StatusOr<EvalResult> r = RunEvaluation(config, w->weights, eo);
  ASSERT_TRUE(r.ok()) << r.status();
  ASSERT_FALSE(r->calibration.empty());

  StatusOr<std::unique_ptr<nn::Network>> s = nn::NetworkFromProto([&] {
    proto::NnWeights n;
    EXPECT_TRUE(n.ParseFromString(w->weights.p_success_network()));
    return n;
  }());
  ASSERT_TRUE(s.ok()) << s.status();
  for (const CalibrationSample& c : r->calibration) {
    SCOPED_TRACE("episode " + std::to_string(c.episode) + " step " +
                 std::to_string(c.step));
    // Row: episode c.episode, k = step / stride (steps 0, 10, 20, ...).
    int row = -1;
    for (int i = 0, k = 0; i < ex->size(); ++i) {
      if (ex->episodes[i] != c.episode) continue;
      if (k++ == c.step / so.stride) {
        row = i;
        break;
      }
    }
    ASSERT_GE(row, 0);
    EXPECT_FLOAT_EQ(ex->extras[2 * row],
                    nn::TimeLeftFraction(static_cast<uint32_t>(c.step),
                                         config.env().frame_skip(), 90));
    EXPECT_FLOAT_EQ(ex->extras[2 * row + 1], c.lap_left);
    std::vector<float> input(ex->state_size);
    for (int k = 0; k < ex->state_size; ++k) {
      input[k] = ex->pixels[size_t(row) * ex->state_size + k] / 255.0f;
    }
    const auto out = (*s)->Forward(input.data(), 1, &ex->extras[2 * row]);
    ASSERT_TRUE(c.p_success.has_value());
    EXPECT_FLOAT_EQ(out(c.action, 0), static_cast<float>(*c.p_success));
  }
}

TEST(ReferenceSuccessNetworkTest, IsScoredOnTheSameStatesAsThePolicys) {
  const proto::RunConfig config = ConfigWithSuccessNetwork();
  const std::string path = testing::WriteCheckpoint(config, "reference.ckpt");
  StatusOr<CheckpointWeights> w = LoadCheckpointWeights(config, path);
  ASSERT_TRUE(w.ok()) << w.status();
  EvalOptions o;
  o.episodes = 1;
  o.seed_base = 40;
  o.max_frames = 90;
  o.calibration_episodes = 1;
  o.calibration_interval = 10;
  o.rollouts_per_action = 1;
  o.horizon_steps = 3;
  o.calibration_greedy_only = true;
  // The policy's own success network as the reference: the same numbers.
  o.reference_success_network = w->weights.p_success_network();
  StatusOr<EvalResult> r = RunEvaluation(config, w->weights, o);
  ASSERT_TRUE(r.ok()) << r.status();
  ASSERT_FALSE(r->calibration.empty());
  for (const CalibrationSample& s : r->calibration) {
    ASSERT_TRUE(s.p_success.has_value() && s.p_success_reference.has_value());
    EXPECT_EQ(*s.p_success, *s.p_success_reference);
  }
  bool listed = false;
  for (const auto& [method, pairs] : MethodPairs(r->calibration, true)) {
    listed |= method == kMethodSuccessReference;
  }
  EXPECT_TRUE(listed);

  // A reference for other states is refused.
  proto::RunConfig stack4 = config;
  stack4.mutable_env()->set_frame_stack(4);
  StatusOr<CheckpointWeights> w4 = LoadCheckpointWeights(
      stack4, testing::WriteCheckpoint(stack4, "reference4.ckpt"));
  ASSERT_TRUE(w4.ok()) << w4.status();
  o.reference_success_network = w4->weights.p_success_network();
  EXPECT_EQ(RunEvaluation(config, w->weights, o).status().code(),
            StatusCode::kInvalidArgument);
}

}  // namespace
}  // namespace xgdrl::eval
