// Per-sample losses between a prediction p (the network output for the taken
// action) and a target t. The training step averages w_i * loss_i over the
// batch (w = importance weights, 1 if absent).
//   kMse:   (p - t)^2                                  d/dp = 2 (p - t)
//   kHuber: 0.5 e^2 if |e| <= d, else d (|e| - 0.5 d)  with e = p - t
//   kBinaryCrossEntropy: -(t log p + (1 - t) log(1 - p)), p clipped to
//           [1e-7, 1 - 1e-7] as Keras does (zero gradient outside).
// Keras' MSE also divides by the number of outputs (its "mean" runs over the
// action axis, where the untaken actions contribute 0). That constant factor
// changes Adam's step only through epsilon, so it is not reproduced.
#ifndef XGDRL_NN_LOSS_H_
#define XGDRL_NN_LOSS_H_

#include <string>

#include "common/status.h"

namespace xgdrl::nn {

enum class LossKind { kMse, kHuber, kBinaryCrossEntropy };

struct LossConfig {
  LossKind kind = LossKind::kMse;
  double huber_delta = 1.0;  // Keras Huber default
};

// "mse", "huber", "bce" <-> LossKind.
StatusOr<LossKind> ParseLossKind(const std::string& name);
const char* LossKindName(LossKind kind);

inline constexpr double kBceClip = 1e-7;  // Keras backend epsilon

template <typename T>
T LossValue(const LossConfig& config, T p, T t);
template <typename T>
T LossGradient(const LossConfig& config, T p, T t);  // d loss / d p

// BCE fused with a sigmoid, from the logit z (p = sigmoid(z)): numerically
// stable value max(z, 0) - z t + log(1 + exp(-|z|)) and gradient p - t.
template <typename T>
T BceFromLogitValue(T z, T t);
template <typename T>
T BceFromLogitGradient(T z, T t);  // d loss / d z

}  // namespace xgdrl::nn

#endif  // XGDRL_NN_LOSS_H_
