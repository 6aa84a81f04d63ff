// Parameter-free element-wise and reshaping layers.
//   ReLU:    y = max(x, 0);  dx = dy * [y > 0]
//   Sigmoid: y = 1 / (1 + exp(-x));  dx = dy * y * (1 - y)
//   Flatten: C x H x W -> C*H*W x 1 x 1 (a copy; the layout is already flat)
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
