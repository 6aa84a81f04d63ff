#include "nn/layers/conv2d.h"

#include <algorithm>

#include "common/check.h"

namespace xgdrl::nn {

template <typename T>
Shape Conv2D<T>::OutputShape(Shape in, int filters, int kernel, int stride) {
  XG_CHECK(kernel >= 1 && kernel <= in.h && kernel <= in.w && stride >= 1 &&
           filters >= 1)
      << "conv " << in.ToString() << " k=" << kernel << " s=" << stride;
  return Shape{filters, (in.h - kernel) / stride + 1,
               (in.w - kernel) / stride + 1};
}

template <typename T>
Conv2D<T>::Conv2D(std::string name, Shape in, int filters, int kernel,
                  int stride)
    : Layer<T>(std::move(name), in, OutputShape(in, filters, kernel, stride)),
      filters_(filters),
      kernel_(kernel),
      stride_(stride),
      positions_(this->output_shape().h * this->output_shape().w),
      patch_(in.c * kernel * kernel),
      plane_h_((in.h + stride - 1) / stride),
      plane_w_((in.w + stride - 1) / stride) {}

template <typename T>
std::vector<ParamSpec> Conv2D<T>::param_specs() const {
  const int c = this->input_shape().c;
  const int kk = kernel_ * kernel_;
  return {{"weight", {filters_, c, kernel_, kernel_}, c * kk, filters_ * kk},
          {"bias", {filters_}, 0, 0}};
}

template <typename T>
void Conv2D<T>::BindParams(const std::vector<T*>& values,
                           const std::vector<T*>& grads) {
  XG_CHECK(values.size() == 2 && grads.size() == 2);
  weight_ = values[0];
  bias_ = values[1];
  dweight_ = grads[0];
  dbias_ = grads[1];
}

template <typename T>
void Conv2D<T>::EnsureScratch(int threads) {
  if (static_cast<int>(scratch_.size()) >= threads) return;
  scratch_.resize(threads);
  const size_t pk = size_t{static_cast<size_t>(positions_)} * patch_;
  for (Scratch& s : scratch_) {
    s.patches.resize(pk);
    s.dpatches.resize(pk);
    s.dweight.resize(size_t{static_cast<size_t>(patch_)} * filters_);
    s.dbias.resize(filters_);
    if (stride_ > 1) {
      s.planes.assign(size_t{static_cast<size_t>(this->input_shape().c)} *
                          stride_ * stride_ * plane_h_ * plane_w_,
                      T(0));
    }
  }
}

// Column kk = (c, kh, kw) of A holds in[c][oh*s + kh][ow*s + kw] for all
// output positions (oh, ow). With phase planes that element is
// plane(c, kh % s, kw % s)[oh + kh / s][ow + kw / s]: each (kk, oh) is one
// contiguous run of OW values (a strided gather costs several times more).
template <typename T>
void Conv2D<T>::Im2Col(const T* in, Scratch& scratch) const {
  const Shape& is = this->input_shape();
  const int oh_n = this->output_shape().h;
  const int ow_n = this->output_shape().w;
  const int s = stride_;
  const T* base = in;
  int pw_stride = is.w;
  int64_t plane_size = int64_t{is.h} * is.w;
  if (s > 1) {
    T* planes = scratch.planes.data();
    plane_size = int64_t{plane_h_} * plane_w_;
    for (int c = 0; c < is.c; ++c) {
      for (int h = 0; h < is.h; ++h) {
        const T* src = in + (int64_t{c} * is.h + h) * is.w;
        T* row = planes + ((int64_t{c} * s + h % s) * s) * plane_size +
                 int64_t{h / s} * plane_w_;
        for (int pw = 0; pw < s; ++pw) {
          T* dst = row + pw * plane_size;
          const int count = (is.w - pw + s - 1) / s;
          for (int j = 0; j < count; ++j) dst[j] = src[j * s + pw];
        }
      }
    }
    base = planes;
    pw_stride = plane_w_;
  }
  T* dst = scratch.patches.data();
  for (int c = 0; c < is.c; ++c) {
    for (int kh = 0; kh < kernel_; ++kh) {
      for (int kw = 0; kw < kernel_; ++kw) {
        const T* plane =
            base + ((int64_t{c} * s + kh % s) * s + kw % s) * plane_size;
        const T* src = plane + int64_t{kh / s} * pw_stride + kw / s;
        for (int oh = 0; oh < oh_n; ++oh) {
          for (int ow = 0; ow < ow_n; ++ow) dst[ow] = src[ow];
          src += pw_stride;
          dst += ow_n;
        }
      }
    }
  }
}

template <typename T>
void Conv2D<T>::Col2Im(const T* dpatches, T* grad_in) const {
  const Shape& is = this->input_shape();
  const int oh_n = this->output_shape().h;
  const int ow_n = this->output_shape().w;
  std::fill(grad_in, grad_in + is.size(), T(0));
  const T* src = dpatches;
  for (int c = 0; c < is.c; ++c) {
    for (int kh = 0; kh < kernel_; ++kh) {
      for (int kw = 0; kw < kernel_; ++kw) {
        for (int oh = 0; oh < oh_n; ++oh) {
          T* dst = grad_in + (c * is.h + oh * stride_ + kh) * is.w + kw;
          for (int ow = 0; ow < ow_n; ++ow) dst[ow * stride_] += src[ow];
          src += ow_n;
        }
      }
    }
  }
}

template <typename T>
void Conv2D<T>::Forward(const T* in, int n, T* out, ThreadPool* pool) {
  EnsureScratch(NumThreads(pool));
  const int64_t in_size = this->input_shape().size();
  const int64_t out_size = this->output_shape().size();
  ConstMatrixMapT<T> w(weight_, patch_, filters_);
  ForRange(pool, n, [&](int begin, int end, int thread) {
    Scratch& s = scratch_[thread];
    MatrixMapT<T> a(s.patches.data(), positions_, patch_);
    for (int i = begin; i < end; ++i) {
      Im2Col(in + i * in_size, s);
      MatrixMapT<T> y(out + i * out_size, positions_, filters_);
      y.noalias() = a * w;
      for (int f = 0; f < filters_; ++f) y.col(f).array() += bias_[f];
    }
  });
}

// With Y = A W + 1 b^T per sample: dW = sum_i A_i^T dY_i, db = sum_i
// colsum(dY_i), dA_i = dY_i W^T, and dX_i = col2im(dA_i).
template <typename T>
void Conv2D<T>::Backward(const T* in, const T* /*out*/, const T* grad_out,
                         int n, T* grad_in, ThreadPool* pool) {
  const int threads = NumThreads(pool);
  EnsureScratch(threads);
  const int64_t in_size = this->input_shape().size();
  const int64_t out_size = this->output_shape().size();
  ConstMatrixMapT<T> w(weight_, patch_, filters_);
  for (Scratch& s : scratch_) {
    std::fill(s.dweight.begin(), s.dweight.end(), T(0));
    std::fill(s.dbias.begin(), s.dbias.end(), T(0));
  }
  ForRange(pool, n, [&](int begin, int end, int thread) {
    Scratch& s = scratch_[thread];
    MatrixMapT<T> a(s.patches.data(), positions_, patch_);
    MatrixMapT<T> da(s.dpatches.data(), positions_, patch_);
    MatrixMapT<T> dw(s.dweight.data(), patch_, filters_);
    VectorMapT<T> db(s.dbias.data(), filters_);
    for (int i = begin; i < end; ++i) {
      Im2Col(in + i * in_size, s);
      ConstMatrixMapT<T> dy(grad_out + i * out_size, positions_, filters_);
      dw.noalias() += a.transpose() * dy;
      db += dy.colwise().sum().transpose();
      if (grad_in != nullptr) {
        da.noalias() = dy * w.transpose();
        Col2Im(s.dpatches.data(), grad_in + i * in_size);
      }
    }
  });
  MatrixMapT<T> dw_total(dweight_, patch_, filters_);
  VectorMapT<T> db_total(dbias_, filters_);
  dw_total = MatrixMapT<T>(scratch_[0].dweight.data(), patch_, filters_);
  db_total = VectorMapT<T>(scratch_[0].dbias.data(), filters_);
  for (int t = 1; t < threads; ++t) {
    dw_total += MatrixMapT<T>(scratch_[t].dweight.data(), patch_, filters_);
    db_total += VectorMapT<T>(scratch_[t].dbias.data(), filters_);
  }
}

template class Conv2D<float>;
template class Conv2D<double>;

}  // namespace xgdrl::nn
