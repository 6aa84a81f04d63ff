#include "nn/layers/activations.h"

#include <algorithm>

#include "common/check.h"

namespace xgdrl::nn {

template <typename T>
void ReLU<T>::Forward(const T* in, int n, T* out, ThreadPool*) {
  const int64_t size = this->input_shape().size() * n;
  ConstVectorMapT<T> x(in, size);
  VectorMapT<T> y(out, size);
  y = x.cwiseMax(T(0));
}

template <typename T>
void ReLU<T>::Backward(const T*, const T* out, const T* grad_out, int n,
                       T* grad_in, ThreadPool*) {
  if (grad_in == nullptr) return;
  const int64_t size = this->input_shape().size() * n;
  ConstVectorMapT<T> y(out, size);
  ConstVectorMapT<T> dy(grad_out, size);
  VectorMapT<T> dx(grad_in, size);
  dx = (y.array() > T(0)).select(dy, T(0));
}

template <typename T>
void Sigmoid<T>::Forward(const T* in, int n, T* out, ThreadPool*) {
  const int64_t size = this->input_shape().size() * n;
  ConstVectorMapT<T> x(in, size);
  VectorMapT<T> y(out, size);
  y = (T(1) + (-x.array()).exp()).inverse();
}

template <typename T>
void Sigmoid<T>::Backward(const T*, const T* out, const T* grad_out, int n,
                          T* grad_in, ThreadPool*) {
  if (grad_in == nullptr) return;
  const int64_t size = this->input_shape().size() * n;
  ConstVectorMapT<T> y(out, size);
  ConstVectorMapT<T> dy(grad_out, size);
  VectorMapT<T> dx(grad_in, size);
  dx = dy.array() * y.array() * (T(1) - y.array());
}

template <typename T>
void Flatten<T>::Forward(const T* in, int n, T* out, ThreadPool*) {
  std::copy(in, in + this->input_shape().size() * n, out);
}

template <typename T>
void Flatten<T>::Backward(const T*, const T*, const T* grad_out, int n,
                          T* grad_in, ThreadPool*) {
  if (grad_in == nullptr) return;
  std::copy(grad_out, grad_out + this->input_shape().size() * n, grad_in);
}

template <typename T>
void AppendInputs<T>::Forward(const T* in, int n, T* out, ThreadPool*) {
  XG_CHECK(values_ != nullptr) << this->name() << ": no side values set";
  const int64_t d = this->input_shape().size();
  const int64_t w = d + extras_;
  for (int i = 0; i < n; ++i) {
    std::copy(in + i * d, in + (i + 1) * d, out + i * w);
    std::copy(values_ + int64_t{i} * extras_,
              values_ + int64_t{i + 1} * extras_, out + i * w + d);
  }
}

template <typename T>
void AppendInputs<T>::Backward(const T*, const T*, const T* grad_out, int n,
                               T* grad_in, ThreadPool*) {
  if (grad_in == nullptr) return;
  const int64_t d = this->input_shape().size();
  const int64_t w = d + extras_;
  for (int i = 0; i < n; ++i) {
    std::copy(grad_out + i * w, grad_out + i * w + d, grad_in + i * d);
  }
}

template <typename T>
Dueling<T>::Dueling(std::string name, Shape in)
    : Layer<T>(std::move(name), in,
               Shape{static_cast<int>(in.size()) - 1, 1, 1}) {
  XG_CHECK(in.size() >= 2) << "dueling input " << in.ToString();
}

template <typename T>
void Dueling<T>::Forward(const T* in, int n, T* out, ThreadPool*) {
  const int actions = this->output_shape().c;
  ConstMatrixMapT<T> x(in, actions + 1, n);
  MatrixMapT<T> y(out, actions, n);
  for (int i = 0; i < n; ++i) {
    const T offset = x(0, i) - x.col(i).tail(actions).mean();
    y.col(i) = x.col(i).tail(actions).array() + offset;
  }
}

// dq_a/dv = 1 and dq_a/dadv_j = [a == j] - 1/A, so dv = sum(dq) and
// dadv = dq - mean(dq).
template <typename T>
void Dueling<T>::Backward(const T*, const T*, const T* grad_out, int n,
                          T* grad_in, ThreadPool*) {
  if (grad_in == nullptr) return;
  const int actions = this->output_shape().c;
  ConstMatrixMapT<T> dy(grad_out, actions, n);
  MatrixMapT<T> dx(grad_in, actions + 1, n);
  for (int i = 0; i < n; ++i) {
    dx(0, i) = dy.col(i).sum();
    dx.col(i).tail(actions) = dy.col(i).array() - dy.col(i).mean();
  }
}

#define XGDRL_NN_INSTANTIATE(L) \
  template class L<float>;      \
  template class L<double>;
XGDRL_NN_INSTANTIATE(ReLU)
XGDRL_NN_INSTANTIATE(Sigmoid)
XGDRL_NN_INSTANTIATE(Flatten)
XGDRL_NN_INSTANTIATE(AppendInputs)
XGDRL_NN_INSTANTIATE(Dueling)
#undef XGDRL_NN_INSTANTIATE

}  // namespace xgdrl::nn
