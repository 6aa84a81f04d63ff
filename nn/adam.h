// Adam as implemented by Keras / TensorFlow (tf.keras.optimizers.Adam and
// its ApplyAdam kernel), with optional global-norm gradient clipping.
//
// Step t (starting at 1), for every parameter x with gradient g:
//   m = b1 m + (1 - b1) g
//   v = b2 v + (1 - b2) g^2
//   x -= lr * sqrt(1 - b2^t) / (1 - b1^t) * m / (sqrt(v) + eps)
// i.e. eps is added outside the square root of the *uncorrected* v (the
// "epsilon hat" of Kingma & Ba, section 2); equivalently
//   x -= lr * m_hat / (sqrt(v_hat) + eps / sqrt(1 - b2^t)).
// PyTorch adds eps to sqrt(v_hat) instead; tiny-dnn puts it inside the sqrt.
// Defaults are Keras': lr 1e-3, b1 0.9, b2 0.999, eps 1e-7.
//
// State (m, v) is keyed by the parameter's stable name (ParamView::name), not
// by address, so it survives buffer moves and can be checkpointed.
// Not thread-safe.
#ifndef XGDRL_NN_ADAM_H_
#define XGDRL_NN_ADAM_H_

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "common/status.h"
#include "nn/types.h"

namespace xgdrl::nn {

struct AdamConfig {
  double learning_rate = 1e-3;
  double beta1 = 0.9;
  double beta2 = 0.999;
  double epsilon = 1e-7;
  // If > 0, gradients are scaled by min(1, clip / ||g||) first, where ||g|| is
  // the L2 norm over all parameters together (Keras global_clipnorm).
  double clip_global_norm = 0.0;
};

class Adam {
 public:
  struct Moments {
    AlignedVector<float> m;
    AlignedVector<float> v;
  };

  explicit Adam(const AdamConfig& config) : config_(config) {}

  const AdamConfig& config() const { return config_; }
  // Takes effect from the next Step (a schedule); the moments are kept.
  void set_learning_rate(double learning_rate) {
    config_.learning_rate = learning_rate;
  }

  // One update of every parameter in params (t += 1). Clipping, if enabled,
  // rescales the gradients in place. Moments of a name seen for the first
  // time start at zero. REQUIRES: a name keeps its size across calls.
  void Step(const std::vector<ParamView<float>>& params);

  int64_t step() const { return step_; }
  // Global gradient L2 norm seen by the last Step (before clipping).
  double last_grad_norm() const { return last_grad_norm_; }
  const std::map<std::string, Moments>& moments() const { return moments_; }

  // Replaces the state (checkpoint restore). InvalidArgument if step < 0 or
  // some m and v sizes differ.
  Status Restore(int64_t step, std::map<std::string, Moments> moments);

 private:
  AdamConfig config_;
  int64_t step_ = 0;
  double last_grad_norm_ = 0.0;
  std::map<std::string, Moments> moments_;
};

}  // namespace xgdrl::nn

#endif  // XGDRL_NN_ADAM_H_
