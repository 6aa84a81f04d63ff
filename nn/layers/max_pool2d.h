// 2x2 max pooling with stride 2 (Keras MaxPooling2D(2), valid: an odd last
// row/column is dropped). Output C x floor(H/2) x floor(W/2).
// Forward stores nothing extra (branch-free max); Backward finds the winner
// by comparing the inputs with the output (first maximum in the order
// top-left, top-right, bottom-left, bottom-right) and routes the gradient
// there.
#ifndef XGDRL_NN_LAYERS_MAX_POOL2D_H_
#define XGDRL_NN_LAYERS_MAX_POOL2D_H_

#include "nn/layer.h"

namespace xgdrl::nn {

template <typename T>
class MaxPool2D : public Layer<T> {
 public:
  // REQUIRES: in.h >= 2 and in.w >= 2.
  MaxPool2D(std::string name, Shape in);

  void Forward(const T* in, int n, T* out, ThreadPool* pool) override;
  void Backward(const T* in, const T* out, const T* grad_out, int n, T* grad_in,
                ThreadPool* pool) override;
};

}  // namespace xgdrl::nn

#endif  // XGDRL_NN_LAYERS_MAX_POOL2D_H_
