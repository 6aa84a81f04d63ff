// Adam against hand-computed Keras updates, gradient clipping, and the
// losses' derivatives.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "nn/adam.h"
#include "nn/loss.h"
#include "tests/nn/gradcheck.h"

namespace xgdrl::nn {
namespace {

// Expected values computed by hand (in double) from the Keras/TF update
//   x -= lr * sqrt(1 - b2^t) / (1 - b1^t) * m / (sqrt(v) + eps)
// with lr 0.1, b1 0.9, b2 0.999, eps 1e-7.
TEST(AdamTest, TwoStepsMatchHandComputedKerasUpdate) {
  AdamConfig config;
  config.learning_rate = 0.1;
  Adam adam(config);
  std::vector<float> a = {1.0f}, ga(1), b = {-2.0f}, gb(1);
  std::vector<ParamView<float>> params = {{"a", {1}, a.data(), ga.data(), 1},
                                          {"b", {1}, b.data(), gb.data(), 1}};

  ga[0] = 0.5f;
  gb[0] = 2e-6f;  // tiny gradient: sqrt(v) ~ eps, so eps placement matters
  adam.Step(params);
  EXPECT_EQ(adam.step(), 1);
  EXPECT_NEAR(a[0], 0.9000006324515321, 1e-6);
  // PyTorch's m_hat / (sqrt(v_hat) + eps) would give -2.0952; Keras' eps-hat
  // form gives -2.0387.
  EXPECT_NEAR(b[0], -2.0387425886722794, 1e-5);
  EXPECT_NEAR(adam.moments().at("a").m[0], 0.05, 1e-7);  // float32 rounding
  EXPECT_NEAR(adam.moments().at("a").v[0], 0.00025, 1e-8);

  ga[0] = -0.25f;
  gb[0] = 1e-6f;
  adam.Step(params);
  EXPECT_EQ(adam.step(), 2);
  EXPECT_NEAR(a[0], 0.8733670792079219, 1e-6);
  EXPECT_NEAR(b[0], -2.0773456828702592, 1e-5);
  EXPECT_NEAR(adam.moments().at("a").m[0], 0.02, 1e-7);
  EXPECT_NEAR(adam.moments().at("a").v[0], 0.00031225, 1e-8);
}

TEST(AdamTest, StateIsKeyedByNameNotAddress) {
  Adam adam(AdamConfig{});
  std::vector<float> x1 = {0.0f}, g1 = {1.0f};
  adam.Step({{"w", {1}, x1.data(), g1.data(), 1}});
  // Same name, different buffer: continues the same moments.
  std::vector<float> x2 = {0.0f}, g2 = {1.0f};
  adam.Step({{"w", {1}, x2.data(), g2.data(), 1}});
  EXPECT_EQ(adam.moments().size(), 1u);
  EXPECT_NEAR(adam.moments().at("w").m[0], 0.19, 1e-7);  // 0.9*0.1 + 0.1
}

TEST(AdamTest, GlobalNormClippingScalesAllGradients) {
  AdamConfig config;
  config.clip_global_norm = 1.0;
  Adam adam(config);
  std::vector<float> x = {0.0f, 0.0f}, g = {3.0f, 4.0f};  // norm 5
  adam.Step({{"w", {2}, x.data(), g.data(), 2}});
  EXPECT_NEAR(adam.last_grad_norm(), 5.0, 1e-6);
  EXPECT_NEAR(g[0], 0.6f, 1e-6);
  EXPECT_NEAR(g[1], 0.8f, 1e-6);
  EXPECT_NEAR(adam.moments().at("w").m[1], 0.08, 1e-7);
}

TEST(AdamTest, RestoreRejectsInconsistentState) {
  Adam adam(AdamConfig{});
  std::map<std::string, Adam::Moments> bad;
  bad["w"] = {{1.0f, 2.0f}, {1.0f}};
  EXPECT_EQ(adam.Restore(3, bad).code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(adam.Restore(-1, {}).code(), StatusCode::kInvalidArgument);
  EXPECT_TRUE(adam.Restore(7, {}).ok());
  EXPECT_EQ(adam.step(), 7);
}

TEST(LossTest, GradientsMatchFiniteDifferences) {
  const LossConfig mse{LossKind::kMse, 1.0};
  const LossConfig huber{LossKind::kHuber, 1.0};
  const LossConfig bce{LossKind::kBinaryCrossEntropy, 1.0};
  struct Case {
    LossConfig config;
    double p, t;
  };
  const Case cases[] = {
      {mse, 0.3, -1.2},   {mse, 2.0, 2.5}, {huber, 0.3, 0.1}, {huber, 3.0, 0.5},
      {huber, -2.0, 1.0}, {bce, 0.3, 1.0}, {bce, 0.8, 0.25},  {bce, 0.05, 0.0},
  };
  for (const Case& c : cases) {
    double p = c.p;
    auto f = [&] { return LossValue<double>(c.config, p, c.t); };
    const double num = testing::CentralDifference(f, &p);
    EXPECT_LT(
        testing::RelativeError(LossGradient<double>(c.config, c.p, c.t), num),
        1e-6)
        << LossKindName(c.config.kind) << " p=" << c.p << " t=" << c.t;
  }
}

TEST(LossTest, ValuesMatchDefinitions) {
  EXPECT_DOUBLE_EQ(LossValue<double>({LossKind::kMse, 1.0}, 3.0, 1.0), 4.0);
  EXPECT_DOUBLE_EQ(LossValue<double>({LossKind::kHuber, 1.0}, 0.5, 0.0), 0.125);
  EXPECT_DOUBLE_EQ(LossValue<double>({LossKind::kHuber, 1.0}, 3.0, 0.0), 2.5);
  EXPECT_NEAR(
      LossValue<double>({LossKind::kBinaryCrossEntropy, 1.0}, 0.25, 1.0),
      -std::log(0.25), 1e-12);
  // Clipped like Keras: finite at p = 0.
  EXPECT_NEAR(LossValue<double>({LossKind::kBinaryCrossEntropy, 1.0}, 0.0, 1.0),
              -std::log(1e-7), 1e-9);
}

TEST(LossTest, BceFromLogitMatchesBceOfSigmoid) {
  const LossConfig bce{LossKind::kBinaryCrossEntropy, 1.0};
  for (double z : {-3.0, -0.2, 0.0, 1.5, 4.0}) {
    for (double t : {0.0, 0.3, 1.0}) {
      const double p = 1.0 / (1.0 + std::exp(-z));
      EXPECT_NEAR(BceFromLogitValue(z, t), LossValue(bce, p, t), 1e-12);
      double zz = z;
      auto f = [&] { return BceFromLogitValue(zz, t); };
      EXPECT_LT(testing::RelativeError(BceFromLogitGradient(z, t),
                                       testing::CentralDifference(f, &zz)),
                1e-6);
    }
  }
  // Stable far into saturation.
  EXPECT_TRUE(std::isfinite(BceFromLogitValue(-200.0f, 1.0f)));
  EXPECT_NEAR(BceFromLogitValue(-200.0, 1.0), 200.0, 1e-9);
}

TEST(LossTest, ParseNames) {
  EXPECT_EQ(*ParseLossKind("huber"), LossKind::kHuber);
  EXPECT_EQ(ParseLossKind("l1").status().code(), StatusCode::kInvalidArgument);
}

}  // namespace
}  // namespace xgdrl::nn
