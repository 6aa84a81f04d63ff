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
  ForRange(pool, n, [&](int begin, int end, int) {
    for (int i = begin; i < end; ++i) {
      const T* x = in + i * in_size;
      T* y = out + i * out_size;
      for (int c = 0; c < os.c; ++c) {
        for (int oh = 0; oh < os.h; ++oh) {
          const T* r0 = x + (int64_t{c} * is.h + 2 * oh) * is.w;
          const T* r1 = r0 + is.w;
          for (int ow = 0; ow < os.w; ++ow) {
            y[ow] = std::max(std::max(r0[2 * ow], r0[2 * ow + 1]),
                             std::max(r1[2 * ow], r1[2 * ow + 1]));
          }
          y += os.w;
        }
      }
    }
  });
}

template <typename T>
void MaxPool2D<T>::Backward(const T* in, const T* out, const T* grad_out, int n,
                            T* grad_in, ThreadPool* pool) {
  if (grad_in == nullptr) return;
  const Shape is = this->input_shape();
  const Shape os = this->output_shape();
  const int64_t in_size = is.size();
  const int64_t out_size = os.size();
  const bool covered = is.h == 2 * os.h && is.w == 2 * os.w;
  ForRange(pool, n, [&](int begin, int end, int) {
    for (int i = begin; i < end; ++i) {
      const T* x = in + i * in_size;
      const T* y = out + i * out_size;
      const T* dy = grad_out + i * out_size;
      T* dx = grad_in + i * in_size;
      // An odd last row/column is not in any window: its gradient is 0.
      if (!covered) std::fill(dx, dx + in_size, T(0));
      for (int c = 0; c < os.c; ++c) {
        for (int oh = 0; oh < os.h; ++oh) {
          const int64_t row0 = (int64_t{c} * is.h + 2 * oh) * is.w;
          const T* x0 = x + row0;
          const T* x1 = x0 + is.w;
          T* d0 = dx + row0;
          T* d1 = d0 + is.w;
          for (int ow = 0; ow < os.w; ++ow) {
            const T m = *y++;
            const T g = *dy++;
            const int j = 2 * ow;
            const bool a = x0[j] == m;
            const bool b = !a && x0[j + 1] == m;
            const bool c2 = !a && !b && x1[j] == m;
            const bool d = !a && !b && !c2;
            d0[j] = a ? g : T(0);
            d0[j + 1] = b ? g : T(0);
            d1[j] = c2 ? g : T(0);
            d1[j + 1] = d ? g : T(0);
          }
        }
      }
    }
  });
}

template class MaxPool2D<float>;
template class MaxPool2D<double>;

}  // namespace xgdrl::nn
