#include "nn/network.h"

#include <algorithm>
#include <cmath>

#include "common/seed.h"
#include "nn/init.h"
#include "nn/layers/activations.h"
#include "nn/layers/conv2d.h"
#include "nn/layers/dense.h"
#include "nn/layers/max_pool2d.h"

namespace xgdrl::nn {

template <typename T>
NetworkT<T>::NetworkT(const NetConfig& c) : config_(c) {
  auto add = [this](Layer<T>* layer) { layers_.emplace_back(layer); };
  Shape s{c.in_channels, c.in_size, c.in_size};
  for (size_t i = 0; i < c.convs.size(); ++i) {
    const ConvSpec& conv = c.convs[i];
    const std::string id = std::to_string(i + 1);
    add(new Conv2D<T>("conv" + id, s, conv.filters, conv.kernel, conv.stride));
    add(new ReLU<T>("relu" + id, layers_.back()->output_shape()));
    if (conv.pool) {
      add(new MaxPool2D<T>("pool" + id, layers_.back()->output_shape()));
    }
    s = layers_.back()->output_shape();
  }
  add(new Flatten<T>("flatten", layers_.back()->output_shape()));
  if (c.extra_inputs > 0) {
    appends_.push_back(new AppendInputs<T>(
        "extras", layers_.back()->output_shape(), c.extra_inputs));
    add(appends_.back());
  }
  add(new Dense<T>("fc1", layers_.back()->output_shape(), c.hidden));
  add(new ReLU<T>("relu_fc1", layers_.back()->output_shape()));
  if (c.extras_to_head) {
    appends_.push_back(new AppendInputs<T>(
        "extras_head", layers_.back()->output_shape(), c.extra_inputs));
    add(appends_.back());
  }
  if (c.dueling) {
    add(new Dense<T>("head", layers_.back()->output_shape(),
                     c.num_actions + 1));
    add(new Dueling<T>("dueling", layers_.back()->output_shape()));
  } else {
    add(new Dense<T>("head", layers_.back()->output_shape(), c.num_actions));
    if (c.head == HeadKind::kSigmoid) {
      add(new Sigmoid<T>("sigmoid", layers_.back()->output_shape()));
    }
  }

  // One contiguous buffer for all parameters (and one for gradients), so the
  // optimizer and the gradient checker see flat views.
  int64_t total = 0;
  for (const auto& layer : layers_) {
    for (const ParamSpec& spec : layer->param_specs()) total += spec.size();
  }
  values_.assign(total, T(0));
  grads_.assign(total, T(0));
  int64_t offset = 0;
  for (const auto& layer : layers_) {
    std::vector<T*> v, g;
    for (ParamSpec spec : layer->param_specs()) {
      v.push_back(values_.data() + offset);
      g.push_back(grads_.data() + offset);
      ParamView<T> view{layer->name() + "/" + spec.name, spec.shape, v.back(),
                        g.back(), spec.size()};
      offset += spec.size();
      spec.name = view.name;
      specs_.push_back(std::move(spec));
      params_.push_back(std::move(view));
    }
    layer->BindParams(v, g);
  }
  acts_.resize(layers_.size());
  act_grads_.resize(layers_.size());
}

template <typename T>
StatusOr<std::unique_ptr<NetworkT<T>>> NetworkT<T>::Create(
    const NetConfig& config, uint64_t seed) {
  XG_RETURN_IF_ERROR(ValidateNetConfig(config));
  std::unique_ptr<NetworkT<T>> net(new NetworkT<T>(config));
  net->Init(seed);
  return net;
}

template <typename T>
void NetworkT<T>::Init(uint64_t seed) {
  for (size_t i = 0; i < params_.size(); ++i) {
    GlorotUniform(specs_[i], DeriveSeed(seed, {i}), params_[i].value);
  }
}

template <typename T>
void NetworkT<T>::Reserve(int n) {
  if (n <= capacity_) return;
  capacity_ = n;
  for (size_t i = 0; i < layers_.size(); ++i) {
    const int64_t out = layers_[i]->output_shape().size() * n;
    acts_[i].resize(out);
    act_grads_[i].resize(out);
  }
}

template <typename T>
void NetworkT<T>::PrepareForward(int n, const T* extras) {
  XG_CHECK(n >= 1) << "Forward on an empty batch";
  if (!appends_.empty()) {
    XG_CHECK(extras != nullptr)
        << config_.ToString() << " needs " << config_.extra_inputs
        << " extra inputs per sample";
    for (AppendInputs<T>* append : appends_) append->set_extras(extras);
  }
  Reserve(n);
}

template <typename T>
ConstMatrixMapT<T> NetworkT<T>::ForwardRest(int n) {
  const T* in = acts_[0].data();
  for (size_t i = 1; i < layers_.size(); ++i) {
    layers_[i]->Forward(in, n, acts_[i].data(), pool_);
    in = acts_[i].data();
  }
  return ConstMatrixMapT<T>(acts_.back().data(), num_actions(), n);
}

template <typename T>
ConstMatrixMapT<T> NetworkT<T>::Forward(const T* states, int n,
                                        const T* extras) {
  PrepareForward(n, extras);
  layers_[0]->Forward(states, n, acts_[0].data(), pool_);
  return ForwardRest(n);
}

template <typename T>
ConstMatrixMapT<T> NetworkT<T>::ForwardBytes(const uint8_t* states, int n,
                                             const T* extras) {
  PrepareForward(n, extras);
  // ValidateNetConfig requires a convolution first, and Conv2D takes bytes.
  XG_CHECK(layers_[0]->ForwardBytes(states, n, acts_[0].data(), pool_))
      << layers_[0]->name() << " does not take byte inputs";
  return ForwardRest(n);
}

template <typename T>
StatusOr<T> NetworkT<T>::ComputeGradients(const TrainBatchT<T>& b,
                                          const LossConfig& loss,
                                          T* td_errors) {
  const int n = b.n;
  if (n < 1) return InvalidArgumentError("empty training batch");
  const int actions = num_actions();
  for (int i = 0; i < n; ++i) {
    if (b.actions[i] < 0 || b.actions[i] >= actions) {
      return InvalidArgumentError(
          "action " + std::to_string(b.actions[i]) + " of sample " +
          std::to_string(i) + " outside [0, " + std::to_string(actions) + ")");
    }
    if (!std::isfinite(b.targets[i]) ||
        (b.weights != nullptr && !std::isfinite(b.weights[i]))) {
      return InvalidArgumentError("non-finite target or weight at sample " +
                                  std::to_string(i));
    }
  }
  XG_CHECK((b.states == nullptr) != (b.state_bytes == nullptr))
      << "a training batch has states or state_bytes";
  ConstMatrixMapT<T> y = b.states != nullptr
                             ? Forward(b.states, n, b.extras)
                             : ForwardBytes(b.state_bytes, n, b.extras);

  // A sigmoid head with BCE is differentiated from the logit (the head
  // Dense's output), skipping the sigmoid layer: gradient p - t, no
  // saturation at p = 0 or 1.
  const bool fused_bce = config_.head == HeadKind::kSigmoid &&
                         loss.kind == LossKind::kBinaryCrossEntropy;
  const size_t top = layers_.size() - (fused_bce ? 2 : 1);
  const T* logits = acts_[top].data();
  MatrixMapT<T> dtop(act_grads_[top].data(), actions, n);
  dtop.setZero();
  T total = 0;
  const T inv_n = T(1) / n;
  for (int i = 0; i < n; ++i) {
    const int a = b.actions[i];
    const T w = b.weights != nullptr ? b.weights[i] : T(1);
    const T p = y(a, i);
    const T t = b.targets[i];
    if (td_errors != nullptr) td_errors[i] = t - p;
    if (fused_bce) {
      const T z = logits[int64_t{i} * actions + a];
      total += w * BceFromLogitValue(z, t);
      dtop(a, i) = w * inv_n * BceFromLogitGradient(z, t);
    } else {
      total += w * LossValue(loss, p, t);
      dtop(a, i) = w * inv_n * LossGradient(loss, p, t);
    }
  }
  for (size_t i = top + 1; i-- > 0;) {
    // With bytes, layer 0 (a Conv2D) gets no input, as ForwardBytes allows.
    const T* in = i == 0 ? b.states : acts_[i - 1].data();
    T* grad_in = i == 0 ? nullptr : act_grads_[i - 1].data();
    layers_[i]->Backward(in, acts_[i].data(), act_grads_[i].data(), n, grad_in,
                         pool_);
  }
  return total * inv_n;
}

template <typename T>
void NetworkT<T>::CopyParamsFrom(const NetworkT& other) {
  XG_CHECK(config_ == other.config_)
      << config_.ToString() << " vs " << other.config_.ToString();
  std::copy(other.values_.begin(), other.values_.end(), values_.begin());
}

template <typename T>
void NetworkT<T>::SoftUpdateFrom(const NetworkT& other, T tau) {
  XG_CHECK(config_ == other.config_)
      << config_.ToString() << " vs " << other.config_.ToString();
  XG_CHECK(tau > T(0) && tau <= T(1)) << "tau " << tau;
  flat_params() = (T(1) - tau) * flat_params() + tau * other.flat_params();
}

template class NetworkT<float>;
template class NetworkT<double>;

}  // namespace xgdrl::nn
