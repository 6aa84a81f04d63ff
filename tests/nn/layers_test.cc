// Finite-difference gradient checks of every layer (double precision,
// central differences, random coordinates) and forward-value checks.
#include <gtest/gtest.h>

#include <memory>
#include <random>
#include <vector>

#include "nn/layers/activations.h"
#include "nn/layers/conv2d.h"
#include "nn/layers/dense.h"
#include "nn/layers/max_pool2d.h"
#include "tests/nn/gradcheck.h"

namespace xgdrl::nn {
namespace {

using testing::CentralDifference;
using testing::RelativeError;

// Bound for central differences with h = 1e-6 on O(1) smooth functions in
// double: truncation ~1e-12, rounding ~1e-10; a wrong gradient is off by
// O(1). ReLU/max kinks are not crossed with random inputs at this h.
constexpr double kTol = 1e-6;

// Loss L = sum_j r_j * out_j with fixed random r, so dL/dout = r.
struct Harness {
  Layer<double>* layer;
  int n;
  std::vector<double> in, out, r, params, grads;
  std::mt19937_64 rng{7};

  Harness(Layer<double>* l, int batch, bool positive_input = false)
      : layer(l), n(batch) {
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    in.resize(l->input_shape().size() * n);
    for (double& x : in) x = positive_input ? 0.1 + std::abs(u(rng)) : u(rng);
    out.resize(l->output_shape().size() * n);
    r.resize(out.size());
    for (double& x : r) x = u(rng);
    int64_t total = 0;
    for (const ParamSpec& s : l->param_specs()) total += s.size();
    params.resize(total);
    grads.resize(total);
    for (double& x : params) x = 0.5 * u(rng);
    std::vector<double*> v, g;
    int64_t off = 0;
    for (const ParamSpec& s : l->param_specs()) {
      v.push_back(params.data() + off);
      g.push_back(grads.data() + off);
      off += s.size();
    }
    l->BindParams(v, g);
  }

  double Loss(ThreadPool* pool = nullptr) {
    layer->Forward(in.data(), n, out.data(), pool);
    double s = 0;
    for (size_t j = 0; j < out.size(); ++j) s += r[j] * out[j];
    return s;
  }

  // Checks dL/dparam and dL/din at `samples` random coordinates each.
  void Check(int samples, ThreadPool* pool = nullptr) {
    Loss(pool);
    std::vector<double> grad_in(in.size());
    layer->Backward(in.data(), out.data(), r.data(), n, grad_in.data(), pool);
    const std::vector<double> analytic_params = grads;
    auto f = [&] { return Loss(pool); };
    for (int k = 0; k < samples && !params.empty(); ++k) {
      const size_t i = rng() % params.size();
      const double num = CentralDifference(f, &params[i]);
      EXPECT_LT(RelativeError(analytic_params[i], num), kTol)
          << layer->name() << " param[" << i << "] analytic "
          << analytic_params[i] << " numeric " << num;
    }
    for (int k = 0; k < samples; ++k) {
      const size_t i = rng() % in.size();
      const double num = CentralDifference(f, &in[i]);
      EXPECT_LT(RelativeError(grad_in[i], num), kTol)
          << layer->name() << " input[" << i << "] analytic " << grad_in[i]
          << " numeric " << num;
    }
  }
};

TEST(LayerGradientTest, Conv2DStride3) {
  Conv2D<double> conv("conv", Shape{3, 17, 17}, 4, 5, 3);
  EXPECT_EQ(conv.output_shape(), (Shape{4, 5, 5}));
  Harness h(&conv, 3);
  h.Check(60);
}

TEST(LayerGradientTest, Conv2DStride1) {
  Conv2D<double> conv("conv", Shape{2, 8, 7}, 3, 3, 1);
  EXPECT_EQ(conv.output_shape(), (Shape{3, 6, 5}));
  Harness h(&conv, 2);
  h.Check(60);
}

TEST(LayerGradientTest, Conv2DTwoThreadsMatchesGradient) {
  ThreadPool pool(2);
  Conv2D<double> conv("conv", Shape{2, 11, 11}, 3, 4, 2);
  Harness h(&conv, 5);
  h.Check(40, &pool);
}

TEST(LayerGradientTest, MaxPool) {
  MaxPool2D<double> pool("pool", Shape{3, 7, 6});  // odd height: row dropped
  EXPECT_EQ(pool.output_shape(), (Shape{3, 3, 3}));
  Harness h(&pool, 2);
  h.Check(60);
}

TEST(LayerGradientTest, Dense) {
  Dense<double> dense("fc", Shape{2, 3, 4}, 7);
  Harness h(&dense, 4);
  h.Check(60);
}

TEST(LayerGradientTest, DenseTwoThreads) {
  ThreadPool pool(2);
  Dense<double> dense("fc", Shape{9, 1, 1}, 5);
  Harness h(&dense, 6);
  h.Check(40, &pool);
}

TEST(LayerGradientTest, ReLU) {
  ReLU<double> relu("relu", Shape{5, 2, 2});
  Harness h(&relu, 3);
  h.Check(40);
}

TEST(LayerGradientTest, Sigmoid) {
  Sigmoid<double> sig("sig", Shape{6, 1, 1});
  Harness h(&sig, 3);
  h.Check(30);
}

TEST(LayerGradientTest, Flatten) {
  Flatten<double> flat("flat", Shape{2, 3, 3});
  EXPECT_EQ(flat.output_shape(), (Shape{18, 1, 1}));
  Harness h(&flat, 2);
  h.Check(20);
}

TEST(LayerGradientTest, Dueling) {
  Dueling<double> duel("duel", Shape{5, 1, 1});
  EXPECT_EQ(duel.output_shape(), (Shape{4, 1, 1}));
  Harness h(&duel, 3);
  h.Check(20);
}

TEST(LayerForwardTest, ConvMatchesDirectSum) {
  Conv2D<double> conv("conv", Shape{2, 10, 10}, 3, 4, 3);
  Harness h(&conv, 2);
  h.Loss();
  const Shape os = conv.output_shape();
  for (int i = 0; i < 2; ++i) {
    for (int f = 0; f < os.c; ++f) {
      for (int oh = 0; oh < os.h; ++oh) {
        for (int ow = 0; ow < os.w; ++ow) {
          double want = h.params[3 * 2 * 16 + f];  // bias follows weights
          for (int c = 0; c < 2; ++c) {
            for (int kh = 0; kh < 4; ++kh) {
              for (int kw = 0; kw < 4; ++kw) {
                want +=
                    h.params[((f * 2 + c) * 4 + kh) * 4 + kw] *
                    h.in[i * 200 + (c * 10 + oh * 3 + kh) * 10 + ow * 3 + kw];
              }
            }
          }
          EXPECT_NEAR(h.out[i * os.size() + (f * os.h + oh) * os.w + ow], want,
                      1e-12);
        }
      }
    }
  }
}

// The float forward pass uses a register-blocked direct kernel (the double
// one, checked above, uses im2col + GEMM): they must agree, including
// filter counts that are not a multiple of the kernel's 8-filter block and
// position counts that are not a multiple of its 32-position block.
TEST(LayerForwardTest, FloatDirectKernelsMatchDoubleGemmPath) {
  struct Case {
    Shape in;
    int filters, kernel, stride;
  };
  const Case cases[] = {{{3, 32, 32}, 6, 7, 3},
                        {{6, 15, 15}, 12, 4, 1},
                        {{2, 11, 9}, 9, 3, 2},
                        {{1, 8, 8}, 17, 2, 1}};
  for (const Case& c : cases) {
    Conv2D<double> cd("d", c.in, c.filters, c.kernel, c.stride);
    Conv2D<float> cf("f", c.in, c.filters, c.kernel, c.stride);
    Harness h(&cd, 3);
    h.Loss();
    std::vector<float> in(h.in.begin(), h.in.end());
    std::vector<float> params(h.params.begin(), h.params.end());
    std::vector<float> grads(params.size());
    const int64_t wsize = cf.param_specs()[0].size();
    cf.BindParams({params.data(), params.data() + wsize},
                  {grads.data(), grads.data() + wsize});
    std::vector<float> out(h.out.size());
    cf.Forward(in.data(), 3, out.data(), nullptr);
    for (size_t j = 0; j < out.size(); ++j) {
      ASSERT_NEAR(out[j], h.out[j], 1e-4 * (1 + std::abs(h.out[j])))
          << c.in.ToString() << " f" << c.filters << " k" << c.kernel << " s"
          << c.stride << " at " << j;
    }
    // Weight/bias gradients (direct kernel in float) and input gradient.
    std::vector<double> gin_d(h.in.size());
    cd.Backward(h.in.data(), h.out.data(), h.r.data(), 3, gin_d.data(),
                nullptr);
    std::vector<float> r(h.r.begin(), h.r.end()), gin_f(in.size());
    cf.Backward(in.data(), out.data(), r.data(), 3, gin_f.data(), nullptr);
    for (size_t j = 0; j < grads.size(); ++j) {
      ASSERT_NEAR(grads[j], h.grads[j], 1e-4 * (1 + std::abs(h.grads[j])))
          << c.in.ToString() << " f" << c.filters << " grad " << j;
    }
    for (size_t j = 0; j < gin_f.size(); ++j) {
      ASSERT_NEAR(gin_f[j], gin_d[j], 1e-4 * (1 + std::abs(gin_d[j])))
          << c.in.ToString() << " f" << c.filters << " grad_in " << j;
    }
  }
}

TEST(LayerForwardTest, MaxPoolPicksMaximum) {
  MaxPool2D<float> pool("pool", Shape{1, 2, 4});
  const float in[8] = {1, 5, 2, 0, 3, 4, -1, 7};
  float out[2];
  pool.Forward(in, 1, out, nullptr);
  EXPECT_EQ(out[0], 5.0f);
  EXPECT_EQ(out[1], 7.0f);
}

TEST(LayerForwardTest, DuelingSubtractsMeanAdvantage) {
  Dueling<float> duel("duel", Shape{4, 1, 1});
  const float in[4] = {10, 1, 2, 3};  // v = 10, adv mean 2
  float out[3];
  duel.Forward(in, 1, out, nullptr);
  EXPECT_FLOAT_EQ(out[0], 9.0f);
  EXPECT_FLOAT_EQ(out[1], 10.0f);
  EXPECT_FLOAT_EQ(out[2], 11.0f);
}

}  // namespace
}  // namespace xgdrl::nn
