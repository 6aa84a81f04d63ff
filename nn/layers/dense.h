// Fully connected layer: y = W x + b.
//
// Parameters: "weight" {in, out} (row-major, the Keras kernel layout; as a
// column-major matrix it is W, out x in) and "bias" {out}. The input may have
// any shape; it is used as a flat vector of input_shape().size() features.
// Work is split over the batch (forward, input gradient) and over output
// rows (weight gradient), so no cross-thread reduction is needed.
#ifndef XGDRL_NN_LAYERS_DENSE_H_
#define XGDRL_NN_LAYERS_DENSE_H_

#include "nn/layer.h"

namespace xgdrl::nn {

template <typename T>
class Dense : public Layer<T> {
 public:
  Dense(std::string name, Shape in, int units);

  std::vector<ParamSpec> param_specs() const override;
  void BindParams(const std::vector<T*>& values,
                  const std::vector<T*>& grads) override;
  void Forward(const T* in, int n, T* out, ThreadPool* pool) override;
  void Backward(const T* in, const T* out, const T* grad_out, int n, T* grad_in,
                ThreadPool* pool) override;

 private:
  const int in_;
  const int units_;
  T* weight_ = nullptr;
  T* bias_ = nullptr;
  T* dweight_ = nullptr;
  T* dbias_ = nullptr;
};

}  // namespace xgdrl::nn

#endif  // XGDRL_NN_LAYERS_DENSE_H_
