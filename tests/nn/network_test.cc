// Whole-network gradient checks (double, a small configuration of the
// paper's shape), training-step behaviour, determinism and fitting.
#include "nn/network.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <memory>
#include <random>
#include <vector>

#include "nn/trainer.h"
#include "tests/nn/gradcheck.h"

namespace xgdrl::nn {
namespace {

// Same layer stack as the paper's, smaller: 3x32x32 -> 4@5x5/3 (10x10) ->
// pool (5x5) -> 5@2x2 (4x4) -> pool (2x2) -> 20 -> 10 -> 4 actions.
NetConfig SmallConfig(HeadKind head = HeadKind::kLinear, bool dueling = false) {
  NetConfig c;
  c.in_channels = 3;
  c.in_size = 32;
  c.convs = {{4, 5, 3, true}, {5, 2, 1, true}};
  c.hidden = 10;
  c.num_actions = 4;
  c.head = head;
  c.dueling = dueling;
  return c;
}

template <typename T>
struct Data {
  std::vector<T> states, targets, weights;
  std::vector<int32_t> actions;
  std::vector<T> extras;  // extra_inputs per sample, empty if none
  TrainBatchT<T> batch(bool weighted) const {
    return {states.data(),
            actions.data(),
            targets.data(),
            weighted ? weights.data() : nullptr,
            static_cast<int>(actions.size()),
            extras.empty() ? nullptr : extras.data()};
  }
};

template <typename T>
Data<T> RandomData(const NetConfig& c, int n, uint64_t seed, double tmin,
                   double tmax) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  Data<T> d;
  d.states.resize(c.input_size() * n);
  for (T& x : d.states) x = static_cast<T>(u(rng));
  for (int i = 0; i < n; ++i) {
    d.actions.push_back(static_cast<int32_t>(rng() % c.num_actions));
    d.targets.push_back(static_cast<T>(tmin + (tmax - tmin) * u(rng)));
    d.weights.push_back(static_cast<T>(0.2 + u(rng)));
  }
  for (int i = 0; i < n * c.extra_inputs; ++i) {
    d.extras.push_back(static_cast<T>(u(rng)));
  }
  return d;
}

struct GradCase {
  const char* name;
  HeadKind head;
  bool dueling;
  LossKind loss;
  double tmin, tmax;
  int extras = 0;     // side inputs before fc1
  bool deep = false;  // three unpooled convolutions instead of two pooled
  bool extras_to_head = false;  // the side inputs before the head too
};

NetConfig GradConfig(const GradCase& gc) {
  NetConfig c = SmallConfig(gc.head, gc.dueling);
  if (gc.deep) c.convs = {{3, 4, 2, false}, {4, 3, 2, false}, {4, 3, 1, false}};
  c.extra_inputs = gc.extras;
  c.extras_to_head = gc.extras_to_head;
  return c;
}

class NetworkGradientTest : public ::testing::TestWithParam<GradCase> {};

TEST_P(NetworkGradientTest, MatchesFiniteDifferences) {
  const GradCase& gc = GetParam();
  auto net_or = NetworkT<double>::Create(GradConfig(gc), 11);
  ASSERT_TRUE(net_or.ok()) << net_or.status();
  NetworkT<double>& net = **net_or;
  const Data<double> d =
      RandomData<double>(net.config(), 5, 3, gc.tmin, gc.tmax);
  const TrainBatchT<double> batch = d.batch(/*weighted=*/true);
  const LossConfig loss{gc.loss, 0.5};
  ASSERT_TRUE(net.ComputeGradients(batch, loss, nullptr).ok());
  const std::vector<double> analytic(
      net.flat_grads().data(), net.flat_grads().data() + net.num_params());
  auto f = [&] { return *net.ComputeGradients(batch, loss, nullptr); };
  std::mt19937_64 rng(5);
  // Every parameter tensor, several random coordinates each.
  for (const ParamView<double>& p : net.params()) {
    for (int k = 0; k < 8; ++k) {
      const int64_t j = rng() % p.size;
      const int64_t flat = (p.value - net.flat_params().data()) + j;
      const double num = testing::CentralDifference(f, &p.value[j]);
      EXPECT_LT(testing::RelativeError(analytic[flat], num), 1e-6)
          << gc.name << " " << p.name << "[" << j << "] analytic "
          << analytic[flat] << " numeric " << num;
    }
  }
}

INSTANTIATE_TEST_SUITE_P(
    Heads, NetworkGradientTest,
    ::testing::Values(
        GradCase{"QMse", HeadKind::kLinear, false, LossKind::kMse, -2, 2},
        GradCase{"QHuber", HeadKind::kLinear, false, LossKind::kHuber, -3, 3},
        GradCase{"QDuelingMse", HeadKind::kLinear, true, LossKind::kMse, -2, 2},
        GradCase{"PMse", HeadKind::kSigmoid, false, LossKind::kMse, 0, 1.5},
        GradCase{"PBce", HeadKind::kSigmoid, false,
                 LossKind::kBinaryCrossEntropy, 0, 1},
        GradCase{"PBceTimeInput", HeadKind::kSigmoid, false,
                 LossKind::kBinaryCrossEntropy, 0, 1, /*extras=*/2},
        GradCase{"PBceSideInputsToHead", HeadKind::kSigmoid, false,
                 LossKind::kBinaryCrossEntropy, 0, 1, /*extras=*/2,
                 /*deep=*/false, /*extras_to_head=*/true},
        GradCase{"QDeepDuelingHuber", HeadKind::kLinear, true, LossKind::kHuber,
                 -3, 3, 0, /*deep=*/true}),
    [](const auto& info) { return std::string(info.param.name); });

TEST(NetworkTest, PaperArchitectureHasTheKerasParameterCount) {
  auto net = Network::Create(PaperQConfig(), 1);
  ASSERT_TRUE(net.ok());
  // 6*3*49+6 + 12*6*16+12 + 432*216+216 + 216*12+12 = 98,184.
  EXPECT_EQ((*net)->num_params(), 98184);
  EXPECT_EQ((*net)->params().front().name, "conv1/weight");
  EXPECT_EQ((*net)->params().back().name, "head/bias");
}

TEST(NetworkTest, InvalidConfigIsRejected) {
  NetConfig c = SmallConfig();
  c.in_size = 4;
  EXPECT_EQ(Network::Create(c, 1).status().code(),
            StatusCode::kInvalidArgument);
  c = SmallConfig(HeadKind::kSigmoid, /*dueling=*/true);
  EXPECT_EQ(Network::Create(c, 1).status().code(),
            StatusCode::kInvalidArgument);
}

TEST(NetworkTest, GlorotInitIsBoundedAndBiasesZero) {
  auto net = Network::Create(PaperQConfig(), 9);
  ASSERT_TRUE(net.ok());
  for (const ParamView<float>& p : (*net)->params()) {
    ConstVectorMapT<float> v(p.value, p.size);
    if (p.shape.size() == 1) {
      EXPECT_EQ(v.cwiseAbs().maxCoeff(), 0.0f) << p.name;
      continue;
    }
    const double fan = p.name == "conv1/weight"   ? (3 + 6) * 49
                       : p.name == "conv2/weight" ? (6 + 12) * 16
                       : p.name == "fc1/weight"   ? 432 + 216
                                                  : 216 + 12;
    const float limit = static_cast<float>(std::sqrt(6.0 / fan));
    EXPECT_LE(v.cwiseAbs().maxCoeff(), limit) << p.name;
    EXPECT_GT(v.cwiseAbs().maxCoeff(), 0.9f * limit) << p.name;
    EXPECT_LT(std::abs(v.mean()), 0.1f * limit) << p.name;
  }
}

TEST(NetworkTest, BatchedForwardEqualsPerSampleForward) {
  ThreadPool pool(2);
  auto net = Network::Create(PaperQConfig(), 4);
  ASSERT_TRUE(net.ok());
  const Data<float> d = RandomData<float>(PaperQConfig(), 7, 1, 0, 1);
  MatrixT<float> batched = (*net)->Forward(d.states.data(), 7);
  (*net)->set_thread_pool(&pool);
  MatrixT<float> threaded = (*net)->Forward(d.states.data(), 7);
  (*net)->set_thread_pool(nullptr);
  for (int i = 0; i < 7; ++i) {
    MatrixT<float> one =
        (*net)->Forward(d.states.data() + i * PaperQConfig().input_size(), 1);
    EXPECT_LT((one.col(0) - batched.col(i)).cwiseAbs().maxCoeff(), 1e-5f);
  }
  // A different split may change GEMM blocking (last-bit differences); the
  // result for a fixed thread count is deterministic (tested below).
  EXPECT_LT((threaded - batched).cwiseAbs().maxCoeff(), 1e-5f);
}

TEST(NetworkTest, TwoThreadGradientsMatchSingleThread) {
  ThreadPool pool(2);
  auto net = Network::Create(PaperPConfig(), 4);
  ASSERT_TRUE(net.ok());
  const Data<float> d = RandomData<float>(PaperPConfig(), 9, 1, 0, 1);
  ASSERT_TRUE(
      (*net)->ComputeGradients(d.batch(true), LossConfig{}, nullptr).ok());
  const VectorT<float> single = (*net)->flat_grads();
  (*net)->set_thread_pool(&pool);
  ASSERT_TRUE(
      (*net)->ComputeGradients(d.batch(true), LossConfig{}, nullptr).ok());
  const VectorT<float> threaded = (*net)->flat_grads();
  EXPECT_GT(single.cwiseAbs().maxCoeff(), 0.0f);
  EXPECT_LT((threaded - single).cwiseAbs().maxCoeff(),
            1e-5f * (1 + single.cwiseAbs().maxCoeff()));
}

TEST(NetworkTest, SameSeedSameWeightsAndSameOutputsAfterSteps) {
  auto run = [](uint64_t seed) {
    auto net = Network::Create(SmallConfig(), seed);
    XG_CHECK(net.ok());
    Trainer trainer(net->get(), TrainerConfig{});
    const Data<float> d = RandomData<float>(SmallConfig(), 16, 2, -1, 1);
    std::vector<float> initial(
        (*net)->flat_params().data(),
        (*net)->flat_params().data() + (*net)->num_params());
    for (int k = 0; k < 5; ++k)
      XG_CHECK(trainer.Step(d.batch(true), nullptr).ok());
    MatrixT<float> out = (*net)->Forward(d.states.data(), 16);
    return std::make_pair(initial, out);
  };
  const auto a = run(42), b = run(42), c = run(43);
  EXPECT_EQ(a.first, b.first);
  EXPECT_EQ(a.second, b.second);
  EXPECT_NE(a.first, c.first);
}

// 8-bit states (the learner's frames) give bitwise the outputs, loss and
// gradients of the values byte / 255, for first convolutions of stride 1
// to 4 (the paper's is 3, the NIPS body's 4), and a minibatched Trainer
// step takes each minibatch's own bytes.
TEST(NetworkTest, ByteStatesGiveBitwiseTheirValuesResults) {
  NetConfig stride1 = SmallConfig();
  stride1.convs = {{3, 3, 1, true}, {4, 2, 1, true}};
  NetConfig stride2 = SmallConfig();
  stride2.convs = {{3, 4, 2, false}, {4, 3, 2, false}};
  NetConfig nips = SmallConfig();
  nips.in_channels = 4;
  nips.in_size = 48;
  nips.convs = {{8, 8, 4, false}, {8, 4, 2, false}};
  for (const NetConfig& c :
       {SmallConfig(), stride1, stride2, nips, PaperQConfig()}) {
    SCOPED_TRACE(c.ToString());
    const int n = 6;
    std::mt19937_64 rng(7);
    std::vector<uint8_t> bytes(c.input_size() * n);
    for (uint8_t& b : bytes) b = static_cast<uint8_t>(rng());
    Data<float> d = RandomData<float>(c, n, 3, -1, 1);
    for (size_t i = 0; i < bytes.size(); ++i) {
      d.states[i] = bytes[i] * (1.0f / 255.0f);  // as the decoder scaled them
    }
    auto a = Network::Create(c, 11);
    auto b = Network::Create(c, 11);
    ASSERT_TRUE(a.ok() && b.ok());
    const MatrixT<float> from_values = (*a)->Forward(d.states.data(), n);
    const MatrixT<float> from_bytes = (*b)->ForwardBytes(bytes.data(), n);
    EXPECT_EQ(from_values, from_bytes);

    TrainBatch values_batch = d.batch(true);
    TrainBatch bytes_batch = values_batch;
    bytes_batch.states = nullptr;
    bytes_batch.state_bytes = bytes.data();
    std::vector<float> td_a(n), td_b(n);
    auto la = (*a)->ComputeGradients(values_batch, LossConfig{}, td_a.data());
    auto lb = (*b)->ComputeGradients(bytes_batch, LossConfig{}, td_b.data());
    ASSERT_TRUE(la.ok() && lb.ok());
    EXPECT_EQ(*la, *lb);
    EXPECT_EQ(td_a, td_b);
    const VectorT<float> ga = (*a)->flat_grads(), gb = (*b)->flat_grads();
    EXPECT_GT(ga.cwiseAbs().maxCoeff(), 0.0f);
    EXPECT_EQ(ga, gb);

    TrainerConfig tc;
    tc.minibatch_size = 4;  // a minibatch of 4, then one of 2
    Trainer ta(a->get(), tc), tb(b->get(), tc);
    ASSERT_TRUE(ta.Step(values_batch, nullptr).ok());
    ASSERT_TRUE(tb.Step(bytes_batch, nullptr).ok());
    EXPECT_EQ((*a)->flat_params(), (*b)->flat_params());
  }
}

TEST(NetworkTest, TdErrorsAreTargetMinusTakenActionPrediction) {
  auto net = Network::Create(SmallConfig(), 3);
  ASSERT_TRUE(net.ok());
  const Data<float> d = RandomData<float>(SmallConfig(), 6, 8, -1, 1);
  MatrixT<float> q = (*net)->Forward(d.states.data(), 6);
  std::vector<float> td(6);
  auto loss = (*net)->ComputeGradients(d.batch(false), LossConfig{}, td.data());
  ASSERT_TRUE(loss.ok());
  double mse = 0;
  for (int i = 0; i < 6; ++i) {
    EXPECT_FLOAT_EQ(td[i], d.targets[i] - q(d.actions[i], i));
    mse += td[i] * td[i] / 6;
  }
  EXPECT_NEAR(*loss, mse, 1e-5);
}

TEST(NetworkTest, OnlyTheTakenActionGetsAGradient) {
  // All samples take action 1: the head rows of the other actions get none.
  auto net = Network::Create(SmallConfig(), 3);
  ASSERT_TRUE(net.ok());
  Data<float> d = RandomData<float>(SmallConfig(), 6, 8, -1, 1);
  std::fill(d.actions.begin(), d.actions.end(), 1);
  ASSERT_TRUE(
      (*net)->ComputeGradients(d.batch(false), LossConfig{}, nullptr).ok());
  const ParamView<float>& bias = (*net)->params().back();
  ASSERT_EQ(bias.name, "head/bias");
  EXPECT_EQ(bias.grad[0], 0.0f);
  EXPECT_NE(bias.grad[1], 0.0f);
  EXPECT_EQ(bias.grad[2], 0.0f);
  EXPECT_EQ(bias.grad[3], 0.0f);
}

TEST(NetworkTest, BadBatchesAreInvalidArgument) {
  auto net = Network::Create(SmallConfig(), 3);
  ASSERT_TRUE(net.ok());
  Data<float> d = RandomData<float>(SmallConfig(), 4, 8, -1, 1);
  d.actions[2] = 4;
  auto s = (*net)->ComputeGradients(d.batch(false), LossConfig{}, nullptr);
  EXPECT_EQ(s.status().code(), StatusCode::kInvalidArgument);
  EXPECT_NE(s.status().message().find("action 4 of sample 2"),
            std::string::npos);
  d.actions[2] = 0;
  d.targets[1] = std::nanf("");
  EXPECT_FALSE(
      (*net)->ComputeGradients(d.batch(false), LossConfig{}, nullptr).ok());
  TrainBatch empty;
  EXPECT_FALSE((*net)->ComputeGradients(empty, LossConfig{}, nullptr).ok());
}

TEST(NetworkTest, POutputsStayInUnitInterval) {
  NetConfig c = PaperPConfig();
  auto net = Network::Create(c, 5);
  ASSERT_TRUE(net.ok());
  // Push the head towards saturation with large weights.
  for (const ParamView<float>& p : (*net)->params()) {
    if (p.name == "head/weight") VectorMapT<float>(p.value, p.size) *= 200.0f;
  }
  const Data<float> d = RandomData<float>(c, 8, 6, 0, 1);
  MatrixT<float> y = (*net)->Forward(d.states.data(), 8);
  EXPECT_GE(y.minCoeff(), 0.0f);
  EXPECT_LE(y.maxCoeff(), 1.0f);
}

// A fixed batch of 32 states with regression targets that are a smooth
// function of the state: the network must fit it (training loss falls from
// its initial value to below 2% of the target variance).
void ExpectFits(HeadKind head, LossKind loss_kind, double tmin, double tmax) {
  auto net = Network::Create(SmallConfig(head), 21);
  ASSERT_TRUE(net.ok());
  Data<float> d = RandomData<float>(SmallConfig(head), 32, 4, 0, 1);
  const int64_t in = SmallConfig().input_size();
  double mean = 0, var = 0;
  for (int i = 0; i < 32; ++i) {
    double s = 0;
    for (int64_t j = 0; j < in; ++j) s += d.states[i * in + j] * ((j % 7) - 3);
    d.targets[i] = static_cast<float>(
        tmin +
        (tmax - tmin) / (1 + std::exp(-0.05 * s - 0.7 * d.actions[i] + 1)));
    mean += d.targets[i] / 32;
  }
  for (float t : d.targets) var += (t - mean) * (t - mean) / 32;
  TrainerConfig tc;
  tc.loss.kind = loss_kind;
  tc.adam.learning_rate = 3e-3;
  Trainer trainer(net->get(), tc);
  std::vector<float> td(32);
  double mse = 0;
  for (int k = 0; k < 400; ++k) {
    ASSERT_TRUE(trainer.Step(d.batch(false), td.data()).ok());
  }
  (void)trainer.Step(d.batch(false), td.data());
  for (float e : td) mse += e * e / 32;
  EXPECT_LT(mse, 0.02 * var) << "variance " << var;
}

TEST(NetworkFitTest, QFitsRegressionTargets) {
  ExpectFits(HeadKind::kLinear, LossKind::kMse, -2.0, 3.0);
}

TEST(NetworkFitTest, PFitsProbabilities) {
  ExpectFits(HeadKind::kSigmoid, LossKind::kBinaryCrossEntropy, 0.05, 0.95);
}

TEST(TrainerTest, MinibatchSplitMakesOneAdamStepPerMinibatch) {
  auto a = Network::Create(SmallConfig(), 8);
  auto b = Network::Create(SmallConfig(), 8);
  ASSERT_TRUE(a.ok() && b.ok());
  const Data<float> d = RandomData<float>(SmallConfig(), 64, 9, -1, 1);
  TrainerConfig split;
  split.minibatch_size = 32;
  Trainer ta(a->get(), split);
  ASSERT_TRUE(ta.Step(d.batch(false), nullptr).ok());
  EXPECT_EQ(ta.adam().step(), 2);
  // The same as two whole-batch steps on the two halves.
  Trainer tb(b->get(), TrainerConfig{});
  Data<float> h1 = d, h2 = d;
  const int64_t in = SmallConfig().input_size();
  h1.states.resize(32 * in);
  h1.actions.resize(32);
  h1.targets.resize(32);
  h2.states.erase(h2.states.begin(), h2.states.begin() + 32 * in);
  h2.actions.erase(h2.actions.begin(), h2.actions.begin() + 32);
  h2.targets.erase(h2.targets.begin(), h2.targets.begin() + 32);
  ASSERT_TRUE(tb.Step(h1.batch(false), nullptr).ok());
  ASSERT_TRUE(tb.Step(h2.batch(false), nullptr).ok());
  EXPECT_EQ(MatrixT<float>((*a)->flat_params()),
            MatrixT<float>((*b)->flat_params()));
}

TEST(TrainerTest, TargetNetworkCopyGivesIdenticalOutputs) {
  auto online = Network::Create(SmallConfig(), 1);
  auto target = Network::Create(SmallConfig(), 2);
  ASSERT_TRUE(online.ok() && target.ok());
  const Data<float> d = RandomData<float>(SmallConfig(), 4, 9, -1, 1);
  Trainer t(online->get(), TrainerConfig{});
  ASSERT_TRUE(t.Step(d.batch(false), nullptr).ok());
  (*target)->CopyParamsFrom(**online);
  MatrixT<float> yo = (*online)->Forward(d.states.data(), 4);
  EXPECT_EQ(MatrixT<float>((*target)->Forward(d.states.data(), 4)), yo);
}

TEST(NetworkTest, ExtraInputsChangeTheOutputAndAreNotTrained) {
  NetConfig c = SmallConfig(HeadKind::kSigmoid);
  c.extra_inputs = 1;
  auto net = Network::Create(c, 4);
  ASSERT_TRUE(net.ok()) << net.status();
  Data<float> d = RandomData<float>(c, 2, 7, 0, 1);
  d.extras = {0.0f, 1.0f};
  // Same image twice, different time left: the outputs must differ, and a
  // batch of the two equals their single-sample forwards (to rounding: the
  // dense layers' GEMM may sum a batch of 1 in another order).
  std::copy(d.states.begin(), d.states.begin() + c.input_size(),
            d.states.begin() + c.input_size());
  MatrixT<float> both = (*net)->Forward(d.states.data(), 2, d.extras.data());
  EXPECT_NE(both.col(0), both.col(1));
  MatrixT<float> second =
      (*net)->Forward(d.states.data(), 1, d.extras.data() + 1);
  EXPECT_TRUE(both.col(1).isApprox(second.col(0), 1e-6f))
      << both.col(1).transpose() << " vs " << second.col(0).transpose();
}

// extras_to_head: the head reads the side values beside fc1's units, so with
// fc1's side weights zeroed the side values still move every output, and the
// head's weight matrix has hidden + extras columns.
TEST(NetworkTest, SideInputsToTheHeadReachTheOutputDirectly) {
  NetConfig c = SmallConfig(HeadKind::kSigmoid);
  c.extra_inputs = 2;
  EXPECT_FALSE(ValidateNetConfig([&] {
                 NetConfig bad = c;
                 bad.extra_inputs = 0;
                 bad.extras_to_head = true;
                 return bad;
               }())
                   .ok());
  c.extras_to_head = true;
  auto net = Network::Create(c, 4);
  ASSERT_TRUE(net.ok()) << net.status();
  for (const ParamView<float>& p : (*net)->params()) {
    if (p.name == "head/weight") {
      EXPECT_EQ(p.size, int64_t{c.num_actions} * (c.hidden + 2));
    }
    if (p.name == "fc1/weight") {
      // Column-major (hidden x inputs): the side columns are the last two.
      std::fill(p.value + p.size - 2 * c.hidden, p.value + p.size, 0.0f);
    }
  }
  Data<float> d = RandomData<float>(c, 2, 7, 0, 1);
  std::copy(d.states.begin(), d.states.begin() + c.input_size(),
            d.states.begin() + c.input_size());
  d.extras = {0.0f, 0.0f, 1.0f, 1.0f};
  MatrixT<float> both = (*net)->Forward(d.states.data(), 2, d.extras.data());
  for (int a = 0; a < c.num_actions; ++a) EXPECT_NE(both(a, 0), both(a, 1));
  EXPECT_NE(c.ToString(), SmallConfig(HeadKind::kSigmoid).ToString());
}

TEST(NetworkTest, NatureBodyHasTheExpectedParameterCount) {
  NetConfig c = NatureQConfig();
  auto net = Network::Create(c, 1);
  ASSERT_TRUE(net.ok()) << net.status();
  // 4x96x96: 32@8x8/4 -> 23x23, 64@4x4/2 -> 10x10, 64@3x3/1 -> 8x8.
  const int64_t expected = (32 * 4 * 64 + 32) + (64 * 32 * 16 + 64) +
                           (64 * 64 * 9 + 64) + (64 * 8 * 8 * 512 + 512) +
                           (512 * 12 + 12);
  EXPECT_EQ((*net)->num_params(), expected);
  EXPECT_EQ(ConvOutputSize(c, 2), 8);
}

// Targets that overflow the loss give a non-finite loss: the update is
// refused and the weights stay as they were.
TEST(TrainerTest, NonFiniteLossNeverReachesTheWeights) {
  auto net = Network::Create(SmallConfig(), 1);
  ASSERT_TRUE(net.ok());
  Data<float> d = RandomData<float>(SmallConfig(), 4, 9, -1, 1);
  d.targets[1] = 3e38f;  // finite, but its square overflows float
  const VectorT<float> before = (*net)->flat_params();
  Trainer t(net->get(), TrainerConfig{});
  EXPECT_EQ(t.Step(d.batch(false), nullptr).status().code(),
            StatusCode::kInvalidArgument);
  EXPECT_EQ(VectorT<float>((*net)->flat_params()), before);
}

TEST(TrainerTest, PolyakUpdateMovesTauOfTheWay) {
  auto online = Network::Create(SmallConfig(), 1);
  auto target = Network::Create(SmallConfig(), 2);
  ASSERT_TRUE(online.ok() && target.ok());
  const VectorT<float> before = (*target)->flat_params();
  (*target)->SoftUpdateFrom(**online, 0.25f);
  const VectorT<float> expected =
      0.75f * before + 0.25f * VectorT<float>((*online)->flat_params());
  EXPECT_LT(((*target)->flat_params() - expected).cwiseAbs().maxCoeff(), 1e-6);
  (*target)->SoftUpdateFrom(**online, 1.0f);
  EXPECT_EQ(VectorT<float>((*target)->flat_params()),
            VectorT<float>((*online)->flat_params()));
}

}  // namespace
}  // namespace xgdrl::nn
