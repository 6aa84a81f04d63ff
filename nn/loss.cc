#include "nn/loss.h"

#include <algorithm>
#include <cmath>

namespace xgdrl::nn {

StatusOr<LossKind> ParseLossKind(const std::string& name) {
  if (name == "mse") return LossKind::kMse;
  if (name == "huber") return LossKind::kHuber;
  if (name == "bce") return LossKind::kBinaryCrossEntropy;
  return InvalidArgumentError("unknown loss '" + name +
                              "' (expected mse, huber or bce)");
}

const char* LossKindName(LossKind kind) {
  switch (kind) {
    case LossKind::kMse:
      return "mse";
    case LossKind::kHuber:
      return "huber";
    case LossKind::kBinaryCrossEntropy:
      return "bce";
  }
  return "?";
}

template <typename T>
T LossValue(const LossConfig& config, T p, T t) {
  const T e = p - t;
  switch (config.kind) {
    case LossKind::kMse:
      return e * e;
    case LossKind::kHuber: {
      const T d = static_cast<T>(config.huber_delta);
      const T a = std::abs(e);
      return a <= d ? T(0.5) * e * e : d * (a - T(0.5) * d);
    }
    case LossKind::kBinaryCrossEntropy: {
      const T q = std::clamp(p, T(kBceClip), T(1 - kBceClip));
      return -(t * std::log(q) + (T(1) - t) * std::log(T(1) - q));
    }
  }
  return T(0);
}

template <typename T>
T LossGradient(const LossConfig& config, T p, T t) {
  const T e = p - t;
  switch (config.kind) {
    case LossKind::kMse:
      return T(2) * e;
    case LossKind::kHuber: {
      const T d = static_cast<T>(config.huber_delta);
      return std::clamp(e, -d, d);
    }
    case LossKind::kBinaryCrossEntropy: {
      if (p < T(kBceClip) || p > T(1 - kBceClip)) return T(0);
      return -t / p + (T(1) - t) / (T(1) - p);
    }
  }
  return T(0);
}

template <typename T>
T BceFromLogitValue(T z, T t) {
  return std::max(z, T(0)) - z * t + std::log1p(std::exp(-std::abs(z)));
}

template <typename T>
T BceFromLogitGradient(T z, T t) {
  return T(1) / (T(1) + std::exp(-z)) - t;
}

#define XGDRL_NN_INSTANTIATE(T)                        \
  template T LossValue<T>(const LossConfig&, T, T);    \
  template T LossGradient<T>(const LossConfig&, T, T); \
  template T BceFromLogitValue<T>(T, T);               \
  template T BceFromLogitGradient<T>(T, T);
XGDRL_NN_INSTANTIATE(float)
XGDRL_NN_INSTANTIATE(double)
#undef XGDRL_NN_INSTANTIATE

}  // namespace xgdrl::nn
