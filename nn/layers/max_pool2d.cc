#include "nn/layers/max_pool2d.h"

#include <algorithm>

#include "common/check.h"

namespace xgdrl::nn {
namespace {

Shape PooledShape(Shape in) {
  XG_CHECK(in.h >= 2 && in.w >= 2) << "pool input " << in.ToString();
  return Shape{in.c, in.h / 2, in.w / 2};
}

}  // namespace

template <typename T>
MaxPool2D<T>::MaxPool2D(std::string name, Shape in)
    : Layer<T>(std::move(name), in, PooledShape(in)) {}

template <typename T>
void MaxPool2D<T>::Forward(const T* in, int n, T* out, ThreadPool* pool) {
  const Shape is = this->input_shape();
  const Shape os = this->output_shape();
  const int64_t in_size = is.size();
  const int64_t out_size = os.size();
  if (argmax_.size() < static_cast<size_t>(out_size * n)) {
    argmax_.resize(out_size * n);
  }
  ForRange(pool, n, [&](int begin, int end, int) {
    for (int i = begin; i < end; ++i) {
      const T* x = in + i * in_size;
      T* y = out + i * out_size;
      int32_t* arg = argmax_.data() + i * out_size;
      for (int c = 0; c < os.c; ++c) {
        for (int oh = 0; oh < os.h; ++oh) {
          const int32_t row0 = (c * is.h + 2 * oh) * is.w;
          const int32_t row1 = row0 + is.w;
          for (int ow = 0; ow < os.w; ++ow) {
            int32_t best = row0 + 2 * ow;
            for (int32_t cand :
                 {row0 + 2 * ow + 1, row1 + 2 * ow, row1 + 2 * ow + 1}) {
              if (x[cand] > x[best]) best = cand;
            }
            *arg++ = best;
            *y++ = x[best];
          }
        }
      }
    }
  });
}

template <typename T>
void MaxPool2D<T>::Backward(const T* /*in*/, const T* /*out*/,
                            const T* grad_out, int n, T* grad_in,
                            ThreadPool* pool) {
  if (grad_in == nullptr) return;
  const int64_t in_size = this->input_shape().size();
  const int64_t out_size = this->output_shape().size();
  ForRange(pool, n, [&](int begin, int end, int) {
    for (int i = begin; i < end; ++i) {
      T* dx = grad_in + i * in_size;
      std::fill(dx, dx + in_size, T(0));
      const T* dy = grad_out + i * out_size;
      const int32_t* arg = argmax_.data() + i * out_size;
      for (int64_t j = 0; j < out_size; ++j) dx[arg[j]] += dy[j];
    }
  });
}

template class MaxPool2D<float>;
template class MaxPool2D<double>;

}  // namespace xgdrl::nn
