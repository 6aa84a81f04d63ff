#include "nn/layers/dense.h"

#include "common/check.h"

namespace xgdrl::nn {

template <typename T>
Dense<T>::Dense(std::string name, Shape in, int units)
    : Layer<T>(std::move(name), in, Shape{units, 1, 1}),
      in_(static_cast<int>(in.size())),
      units_(units) {
  XG_CHECK(units >= 1 && in_ >= 1)
      << "dense " << in.ToString() << "->" << units;
}

template <typename T>
std::vector<ParamSpec> Dense<T>::param_specs() const {
  return {{"weight", {in_, units_}, in_, units_}, {"bias", {units_}, 0, 0}};
}

template <typename T>
void Dense<T>::BindParams(const std::vector<T*>& values,
                          const std::vector<T*>& grads) {
  XG_CHECK(values.size() == 2 && grads.size() == 2);
  weight_ = values[0];
  bias_ = values[1];
  dweight_ = grads[0];
  dbias_ = grads[1];
}

template <typename T>
void Dense<T>::Forward(const T* in, int n, T* out, ThreadPool* pool) {
  ConstMatrixMapT<T> w(weight_, units_, in_);
  ConstVectorMapT<T> b(bias_, units_);
  ForRange(pool, n, [&](int begin, int end, int) {
    ConstMatrixMapT<T> x(in + int64_t{begin} * in_, in_, end - begin);
    MatrixMapT<T> y(out + int64_t{begin} * units_, units_, end - begin);
    y.noalias() = w * x;
    y.colwise() += b;
  });
}

// dW = dY X^T, db = rowsum(dY), dX = W^T dY.
template <typename T>
void Dense<T>::Backward(const T* in, const T* /*out*/, const T* grad_out, int n,
                        T* grad_in, ThreadPool* pool) {
  ConstMatrixMapT<T> w(weight_, units_, in_);
  ConstMatrixMapT<T> x(in, in_, n);
  ConstMatrixMapT<T> dy(grad_out, units_, n);
  MatrixMapT<T> dw(dweight_, units_, in_);
  VectorMapT<T> db(dbias_, units_);
  ForRange(pool, units_, [&](int begin, int end, int) {
    const int rows = end - begin;
    dw.middleRows(begin, rows).noalias() =
        dy.middleRows(begin, rows) * x.transpose();
    db.segment(begin, rows) = dy.middleRows(begin, rows).rowwise().sum();
  });
  if (grad_in == nullptr) return;
  ForRange(pool, n, [&](int begin, int end, int) {
    MatrixMapT<T> dx(grad_in + int64_t{begin} * in_, in_, end - begin);
    dx.noalias() = w.transpose() * dy.middleCols(begin, end - begin);
  });
}

template class Dense<float>;
template class Dense<double>;

}  // namespace xgdrl::nn
