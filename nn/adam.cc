#include "nn/adam.h"

#include <cmath>

#include "common/check.h"

namespace xgdrl::nn {

void Adam::Step(const std::vector<ParamView<float>>& params) {
  double sq = 0.0;
  for (const ParamView<float>& p : params) {
    sq += ConstVectorMapT<float>(p.grad, p.size)
              .template cast<double>()
              .squaredNorm();
  }
  last_grad_norm_ = std::sqrt(sq);
  if (config_.clip_global_norm > 0.0 &&
      last_grad_norm_ > config_.clip_global_norm) {
    const float scale =
        static_cast<float>(config_.clip_global_norm / last_grad_norm_);
    for (const ParamView<float>& p : params) {
      VectorMapT<float>(p.grad, p.size) *= scale;
    }
  }

  ++step_;
  const double t = static_cast<double>(step_);
  const float alpha = static_cast<float>(
      config_.learning_rate * std::sqrt(1.0 - std::pow(config_.beta2, t)) /
      (1.0 - std::pow(config_.beta1, t)));
  const float b1 = static_cast<float>(config_.beta1);
  const float b2 = static_cast<float>(config_.beta2);
  const float eps = static_cast<float>(config_.epsilon);
  for (const ParamView<float>& p : params) {
    Moments& mom = moments_[p.name];
    if (mom.m.empty()) {
      mom.m.assign(p.size, 0.0f);
      mom.v.assign(p.size, 0.0f);
    }
    XG_CHECK(static_cast<int64_t>(mom.m.size()) == p.size)
        << p.name << ": Adam state has " << mom.m.size() << " values, param "
        << p.size;
    auto g = ConstVectorMapT<float>(p.grad, p.size).array();
    auto m = VectorMapT<float>(mom.m.data(), p.size).array();
    auto v = VectorMapT<float>(mom.v.data(), p.size).array();
    auto x = VectorMapT<float>(p.value, p.size).array();
    m = b1 * m + (1.0f - b1) * g;
    v = b2 * v + (1.0f - b2) * g.square();
    x -= alpha * m / (v.sqrt() + eps);
  }
}

Status Adam::Restore(int64_t step, std::map<std::string, Moments> moments) {
  if (step < 0) return InvalidArgumentError("negative Adam step count");
  for (const auto& [name, mom] : moments) {
    if (mom.m.size() != mom.v.size()) {
      return InvalidArgumentError("Adam state " + name + ": m has " +
                                  std::to_string(mom.m.size()) + " values, v " +
                                  std::to_string(mom.v.size()));
    }
  }
  step_ = step;
  moments_ = std::move(moments);
  return Status::Ok();
}

}  // namespace xgdrl::nn
