// Parameter-free element-wise and reshaping layers.
//   ReLU:    y = max(x, 0);  dx = dy * [y > 0]
//   Sigmoid: y = 1 / (1 + exp(-x));  dx = dy * y * (1 - y)
//   Flatten: C x H x W -> C*H*W x 1 x 1 (a copy; the layout is already flat)
//   AppendInputs: D x 1 x 1 -> D + E (the input, then E side values per
//            sample from set_extras; no gradient flows to the side values)
//   Dueling: input 1 + A (value, then A advantages) -> A outputs
//            q_a = v + adv_a - mean(adv)  (Wang et al. 2016, eq. 9)
#ifndef XGDRL_NN_LAYERS_ACTIVATIONS_H_
#define XGDRL_NN_LAYERS_ACTIVATIONS_H_

#include "nn/layer.h"

namespace xgdrl::nn {

template <typename T>
class ReLU : public Layer<T> {
 public:
  ReLU(std::string name, Shape in) : Layer<T>(std::move(name), in, in) {}
  void Forward(const T* in, int n, T* out, ThreadPool* pool) override;
  void Backward(const T* in, const T* out, const T* grad_out, int n, T* grad_in,
                ThreadPool* pool) override;
};

template <typename T>
class Sigmoid : public Layer<T> {
 public:
  Sigmoid(std::string name, Shape in) : Layer<T>(std::move(name), in, in) {}
  void Forward(const T* in, int n, T* out, ThreadPool* pool) override;
  void Backward(const T* in, const T* out, const T* grad_out, int n, T* grad_in,
                ThreadPool* pool) override;
};

template <typename T>
class Flatten : public Layer<T> {
 public:
  Flatten(std::string name, Shape in)
      : Layer<T>(std::move(name), in,
                 Shape{static_cast<int>(in.size()), 1, 1}) {}
  void Forward(const T* in, int n, T* out, ThreadPool* pool) override;
  void Backward(const T* in, const T* out, const T* grad_out, int n, T* grad_in,
                ThreadPool* pool) override;
};

template <typename T>
class AppendInputs : public Layer<T> {
 public:
  AppendInputs(std::string name, Shape in, int extras)
      : Layer<T>(std::move(name), in,
                 Shape{static_cast<int>(in.size()) + extras, 1, 1}),
        extras_(extras) {}
  // E x n values, one column per sample; borrowed until the next Forward.
  void set_extras(const T* extras) { values_ = extras; }
  void Forward(const T* in, int n, T* out, ThreadPool* pool) override;
  void Backward(const T* in, const T* out, const T* grad_out, int n, T* grad_in,
                ThreadPool* pool) override;

 private:
  int extras_;
  const T* values_ = nullptr;
};

template <typename T>
class Dueling : public Layer<T> {
 public:
  // REQUIRES: in.size() >= 2 (one value + at least one advantage).
  Dueling(std::string name, Shape in);
  void Forward(const T* in, int n, T* out, ThreadPool* pool) override;
  void Backward(const T* in, const T* out, const T* grad_out, int n, T* grad_in,
                ThreadPool* pool) override;
};

}  // namespace xgdrl::nn

#endif  // XGDRL_NN_LAYERS_ACTIVATIONS_H_
