#include "nn/layers/conv2d.h"

#include <algorithm>
#include <array>
#include <cstring>
#include <type_traits>
#include <utility>

#if defined(__AVX512F__)
#include <immintrin.h>
#endif

#include "common/check.h"

namespace xgdrl::nn {
namespace {

// Positions per padded block: the grid (ld_) and the planes' tail are
// rounded to it; a multiple of every kernel's 2 * kLanes.
constexpr int kBlock = 32;

// The vector the direct kernels compute with: the target's widest float
// register. A vector wider than the hardware's is lowered through memory
// (on AVX2 a 16-float vector made these kernels about 20 times slower),
// and the filter block is sized so that its 2 * kFilterBlock accumulators,
// two input vectors and the broadcast weight stay in registers (32 on
// AVX-512, 16 below it).
#if defined(__AVX512F__)
constexpr int kLanes = 16;
constexpr int kFilterBlock = 8;
#elif defined(__AVX__)
constexpr int kLanes = 8;
constexpr int kFilterBlock = 6;
#else
constexpr int kLanes = 4;
constexpr int kFilterBlock = 6;
#endif
static_assert(kBlock % (2 * kLanes) == 0);
typedef float VF __attribute__((vector_size(kLanes * sizeof(float))));

inline VF LoadV(const float* p) {
  VF v;
  std::memcpy(&v, p, sizeof(v));
  return v;
}
inline void StoreV(float* p, VF v) { std::memcpy(p, &v, sizeof(v)); }

// y[f][q0 .. q0 + 2 kLanes) = sum_k w_kf[k][f0 + f] * slice_k[q0 ..] for FB
// filters, with 2*FB accumulators kept in registers across the K loop.
template <int FB>
void DirectBlock(const float* planes, const int64_t* offsets, int k_n,
                 const float* w_kf, int f_n, int f0, int q0, float* y, int ld) {
  VF acc[FB][2];
  for (int f = 0; f < FB; ++f) acc[f][0] = acc[f][1] = VF{};
  for (int k = 0; k < k_n; ++k) {
    const float* src = planes + offsets[k] + q0;
    const VF x0 = LoadV(src);
    const VF x1 = LoadV(src + kLanes);
    const float* w = w_kf + int64_t{k} * f_n + f0;
#pragma GCC unroll 8
    for (int f = 0; f < FB; ++f) {
      acc[f][0] += x0 * w[f];
      acc[f][1] += x1 * w[f];
    }
  }
  for (int f = 0; f < FB; ++f) {
    StoreV(y + int64_t{f0 + f} * ld + q0, acc[f][0]);
    StoreV(y + int64_t{f0 + f} * ld + q0 + kLanes, acc[f][1]);
  }
}

// lanes[(k*F + f0+f)*kLanes ..] += slice_k[q] * dy_f[q] over q in [0, ld)
// for k in {k0, k0+1} (KB of them) and FB filters; KB*FB accumulators.
template <int KB, int FB>
void DirectGradBlock(const float* planes, const int64_t* offsets, int k0,
                     const float* dy, int ld, int f_n, int f0, float* lanes) {
  VF acc[KB][FB];
  for (int b = 0; b < KB; ++b) {
    for (int f = 0; f < FB; ++f) acc[b][f] = VF{};
  }
  const float* x[KB];
  for (int b = 0; b < KB; ++b) x[b] = planes + offsets[k0 + b];
  for (int q = 0; q < ld; q += kLanes) {
    VF xv[KB];
    for (int b = 0; b < KB; ++b) xv[b] = LoadV(x[b] + q);
#pragma GCC unroll 8
    for (int f = 0; f < FB; ++f) {
      const VF d = LoadV(dy + int64_t{f0 + f} * ld + q);
      for (int b = 0; b < KB; ++b) acc[b][f] += xv[b] * d;
    }
  }
  for (int b = 0; b < KB; ++b) {
    for (int f = 0; f < FB; ++f) {
      float* dst = lanes + (int64_t{k0 + b} * f_n + f0 + f) * kLanes;
      StoreV(dst, LoadV(dst) + acc[b][f]);
    }
  }
}

using BlockFn = void (*)(const float*, const int64_t*, int, const float*, int,
                         int, int, float*, int);
using GradFn = void (*)(const float*, const int64_t*, int, const float*, int,
                        int, int, float*);
// Entry fb - 1 is the kernel for a block of fb filters.
template <size_t... I>
constexpr std::array<BlockFn, sizeof...(I)> BlockTable(
    std::index_sequence<I...>) {
  return {DirectBlock<static_cast<int>(I) + 1>...};
}
template <int KB, size_t... I>
constexpr std::array<GradFn, sizeof...(I)> GradTable(
    std::index_sequence<I...>) {
  return {DirectGradBlock<KB, static_cast<int>(I) + 1>...};
}
constexpr auto kBlockFns = BlockTable(std::make_index_sequence<kFilterBlock>());
template <int KB>
constexpr auto kGradFns =
    GradTable<KB>(std::make_index_sequence<kFilterBlock>());

// Splits one input row into its s phase rows (dst + pw * plane_size).
// A compile-time stride lets the compiler vectorise the de-interleave.
template <int S, typename T>
void SplitRow(const T* __restrict src, int width, int64_t plane_size,
              T* __restrict dst) {
  const int full = width / S;
  for (int pw = 0; pw < S; ++pw) {
    T* d = dst + pw * plane_size;
    for (int j = 0; j < full; ++j) d[j] = src[j * S + pw];
  }
  for (int w = full * S; w < width; ++w) {
    dst[(w - full * S) * plane_size + full] = src[w];
  }
}

#if defined(__AVX512F__)
// Output i of phase pw is element 3i + pw of three loaded vectors a|b|c:
// taken from a|b below 32, else from c.
struct Split3Tables {
  alignas(64) int32_t from_ab[3][16];
  alignas(64) int32_t from_c[3][16];
  __mmask16 from_c_mask[3];
};
constexpr Split3Tables MakeSplit3Tables() {
  Split3Tables t{};
  for (int pw = 0; pw < 3; ++pw) {
    t.from_c_mask[pw] = 0;
    for (int i = 0; i < 16; ++i) {
      const int e = 3 * i + pw;
      t.from_ab[pw][i] = e < 32 ? e : 0;
      t.from_c[pw][i] = e >= 32 ? e - 32 : 0;
      if (e >= 32) {
        t.from_c_mask[pw] =
            static_cast<__mmask16>(t.from_c_mask[pw] | (1u << i));
      }
    }
  }
  return t;
}
alignas(64) constexpr Split3Tables kSplit3 = MakeSplit3Tables();

// Stride 3 on floats (the paper's first layer): 48 inputs -> 16 outputs of
// each phase with two permutes per phase, instead of strided scalar moves.
template <>
void SplitRow<3, float>(const float* __restrict src, int width,
                        int64_t plane_size, float* __restrict dst) {
  const int full = width / 3;
  int j = 0;
  for (; j + 16 <= full; j += 16) {
    const float* s = src + 3 * j;
    const __m512 a = _mm512_loadu_ps(s);
    const __m512 b = _mm512_loadu_ps(s + 16);
    const __m512 c = _mm512_loadu_ps(s + 32);
    for (int pw = 0; pw < 3; ++pw) {
      const __m512 low =
          _mm512_permutex2var_ps(a, _mm512_load_si512(kSplit3.from_ab[pw]), b);
      const __m512 out =
          _mm512_mask_permutexvar_ps(low, kSplit3.from_c_mask[pw],
                                     _mm512_load_si512(kSplit3.from_c[pw]), c);
      _mm512_storeu_ps(dst + pw * plane_size + j, out);
    }
  }
  for (int pw = 0; pw < 3; ++pw) {
    float* d = dst + pw * plane_size;
    for (int k = j; k < full; ++k) d[k] = src[k * 3 + pw];
  }
  for (int w = full * 3; w < width; ++w) {
    dst[(w - full * 3) * plane_size + full] = src[w];
  }
}
#endif

template <typename T>
void SplitRowAnyStride(const T* src, int width, int s, int64_t plane_size,
                       T* dst) {
  for (int w = 0; w < width; ++w) dst[(w % s) * plane_size + w / s] = src[w];
}

}  // namespace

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
      patch_(in.c * kernel * kernel),
      plane_h_((in.h + stride - 1) / stride),
      plane_w_((in.w + stride - 1) / stride),
      padded_(this->output_shape().h * plane_w_),
      ld_((padded_ + kBlock - 1) / kBlock * kBlock) {
  const int64_t plane_size = int64_t{plane_h_} * plane_w_;
  for (int c = 0; c < in.c; ++c) {
    for (int kh = 0; kh < kernel_; ++kh) {
      for (int kw = 0; kw < kernel_; ++kw) {
        slice_offsets_.push_back(
            ((int64_t{c} * stride_ + kh % stride_) * stride_ + kw % stride_) *
                plane_size +
            int64_t{kh / stride_} * plane_w_ + kw / stride_);
      }
    }
  }
  weight_kf_.resize(size_t{static_cast<size_t>(patch_)} * filters_);
}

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

// Slices may run up to PW + k (+ the direct kernel's block rounding) past
// the last plane; the tail is zero.
template <typename T>
size_t Conv2D<T>::PlanesSize() const {
  return size_t{static_cast<size_t>(this->input_shape().c)} * stride_ *
             stride_ * plane_h_ * plane_w_ +
         plane_w_ + kernel_ + kBlock;
}

template <typename T>
void Conv2D<T>::EnsureScratch(int threads) {
  if (static_cast<int>(scratch_.size()) >= threads) return;
  scratch_.resize(threads);
  const size_t qk = size_t{static_cast<size_t>(padded_)} * patch_;
  const size_t planes = PlanesSize();
  for (Scratch& sc : scratch_) {
    sc.dplanes.assign(planes, T(0));
    sc.patches.resize(qk);
    sc.dpatches.resize(qk);
    sc.y.assign(size_t{static_cast<size_t>(ld_)} * filters_, T(0));
    sc.dy.assign(size_t{static_cast<size_t>(ld_)} * filters_, T(0));
    if (std::is_same_v<T, float>) {
      sc.dw_lanes.assign(
          size_t{static_cast<size_t>(patch_)} * filters_ * kLanes, T(0));
    }
    sc.dweight.resize(size_t{static_cast<size_t>(patch_)} * filters_);
    sc.dbias.resize(filters_);
    sc.row_values.resize(this->input_shape().w);
  }
}

template <typename T>
void Conv2D<T>::EnsureBatchPlanes(int n) {
  const size_t need = size_t{static_cast<size_t>(n)} * PlanesSize();
  // Grown only: the zeros ToPlanes relies on stay in place.
  if (batch_planes_.size() < need) batch_planes_.resize(need, T(0));
}

// Space-to-depth; cells of a plane beyond the input stay zero (they are
// only ever read for discarded padded positions). Byte rows are first
// turned into values in row_values (input width), then split like value
// rows.
template <typename T>
template <typename Src>
void Conv2D<T>::ToPlanes(const Src* in, T* planes, T* row_values) const {
  const Shape& is = this->input_shape();
  const int s = stride_;
  const int64_t plane_size = int64_t{plane_h_} * plane_w_;
  constexpr bool kBytes = std::is_same_v<Src, uint8_t>;
  static_assert(kBytes || std::is_same_v<Src, T>);
  for (int c = 0; c < is.c; ++c) {
    for (int h = 0; h < is.h; ++h) {
      const Src* row_in = in + (int64_t{c} * is.h + h) * is.w;
      const T* src;
      if constexpr (kBytes) {
        constexpr T kScale = T(1) / T(255);
        T* v = row_values;
        for (int w = 0; w < is.w; ++w)
          v[w] = static_cast<T>(row_in[w]) * kScale;
        src = v;
      } else {
        src = row_in;
      }
      T* row = planes + ((int64_t{c} * s + h % s) * s) * plane_size +
               int64_t{h / s} * plane_w_;
      switch (s) {
        case 1:
          std::copy(src, src + is.w, row);
          break;
        case 2:
          SplitRow<2>(src, is.w, plane_size, row);
          break;
        case 3:
          SplitRow<3>(src, is.w, plane_size, row);
          break;
        case 4:
          SplitRow<4>(src, is.w, plane_size, row);
          break;
        default:
          SplitRowAnyStride(src, is.w, s, plane_size, row);
      }
    }
  }
}

template <typename T>
void Conv2D<T>::FromPlanes(const T* planes, T* grad_in) const {
  const Shape& is = this->input_shape();
  const int s = stride_;
  const int64_t plane_size = int64_t{plane_h_} * plane_w_;
  for (int c = 0; c < is.c; ++c) {
    for (int h = 0; h < is.h; ++h) {
      T* dst = grad_in + (int64_t{c} * is.h + h) * is.w;
      const T* row = planes + ((int64_t{c} * s + h % s) * s) * plane_size +
                     int64_t{h / s} * plane_w_;
      if (s == 1) {
        std::copy(row, row + is.w, dst);
        continue;
      }
      for (int pw = 0; pw < s; ++pw) {
        const T* src = row + pw * plane_size;
        const int count = (is.w - pw + s - 1) / s;
        for (int j = 0; j < count; ++j) dst[j * s + pw] = src[j];
      }
    }
  }
}

// A(q, (c, kh, kw)) = plane(c, kh % s, kw % s)[q + (kh / s) * PW + kw / s]
// for padded position q = oh * PW + ow: each column is one contiguous copy.
template <typename T>
void Conv2D<T>::Im2Col(const T* planes, T* patches) const {
  const int c_n = this->input_shape().c;
  const int s = stride_;
  const int64_t plane_size = int64_t{plane_h_} * plane_w_;
  T* dst = patches;
  for (int c = 0; c < c_n; ++c) {
    for (int kh = 0; kh < kernel_; ++kh) {
      for (int kw = 0; kw < kernel_; ++kw) {
        const T* src = planes +
                       ((int64_t{c} * s + kh % s) * s + kw % s) * plane_size +
                       int64_t{kh / s} * plane_w_ + kw / s;
        std::copy(src, src + padded_, dst);
        dst += padded_;
      }
    }
  }
}

// The adjoint of Im2Col. Rows of dA at discarded positions are zero (their
// dY is zero), so adding whole slices is exact.
template <typename T>
void Conv2D<T>::Col2Im(const T* dpatches, T* planes) const {
  const int c_n = this->input_shape().c;
  const int s = stride_;
  const int64_t plane_size = int64_t{plane_h_} * plane_w_;
  std::fill(planes, planes + PlanesSize(), T(0));
  const T* src = dpatches;
  for (int c = 0; c < c_n; ++c) {
    for (int kh = 0; kh < kernel_; ++kh) {
      for (int kw = 0; kw < kernel_; ++kw) {
        T* dst = planes +
                 ((int64_t{c} * s + kh % s) * s + kw % s) * plane_size +
                 int64_t{kh / s} * plane_w_ + kw / s;
        for (int q = 0; q < padded_; ++q) dst[q] += src[q];
        src += padded_;
      }
    }
  }
}

template <typename T>
void Conv2D<T>::DirectForward(const T* planes, const T* weight_kf, T* y) const {
  if constexpr (std::is_same_v<T, float>) {
    for (int q0 = 0; q0 < padded_; q0 += 2 * kLanes) {
      for (int f0 = 0; f0 < filters_; f0 += kFilterBlock) {
        const int fb = std::min(kFilterBlock, filters_ - f0);
        kBlockFns[fb - 1](planes, slice_offsets_.data(), patch_, weight_kf,
                          filters_, f0, q0, y, ld_);
      }
    }
  } else {
    XG_CHECK(false) << "direct kernel is float-only";
  }
}

template <typename T>
void Conv2D<T>::Forward(const T* in, int n, T* out, ThreadPool* pool) {
  ForwardFrom(in, n, out, pool);
}

template <typename T>
bool Conv2D<T>::ForwardBytes(const uint8_t* in, int n, T* out,
                             ThreadPool* pool) {
  ForwardFrom(in, n, out, pool);
  return true;
}

template <typename T>
template <typename Src>
void Conv2D<T>::ForwardFrom(const Src* in, int n, T* out, ThreadPool* pool) {
  EnsureScratch(NumThreads(pool));
  EnsureBatchPlanes(n);
  const size_t planes_size = PlanesSize();
  const int64_t in_size = this->input_shape().size();
  const int64_t out_size = this->output_shape().size();
  const int oh_n = this->output_shape().h;
  const int ow_n = this->output_shape().w;
  constexpr bool kDirect = std::is_same_v<T, float>;
  ConstMatrixMapT<T> w(weight_, patch_, filters_);
  if (kDirect) {
    MatrixMapT<T>(weight_kf_.data(), filters_, patch_) = w.transpose();
  }
  ForRange(pool, n, [&](int begin, int end, int thread) {
    Scratch& s = scratch_[thread];
    MatrixMapT<T> a(s.patches.data(), padded_, patch_);
    Eigen::Map<MatrixT<T>, 0, Eigen::OuterStride<>> y(
        s.y.data(), padded_, filters_, Eigen::OuterStride<>(ld_));
    for (int i = begin; i < end; ++i) {
      T* planes = batch_planes_.data() + i * planes_size;
      ToPlanes(in + i * in_size, planes, s.row_values.data());
      if (kDirect) {
        DirectForward(planes, weight_kf_.data(), s.y.data());
      } else {
        Im2Col(planes, s.patches.data());
        y.noalias() = a * w;
      }
      T* o = out + i * out_size;
      for (int f = 0; f < filters_; ++f) {
        const T b = bias_[f];
        for (int oh = 0; oh < oh_n; ++oh) {
          const T* src = s.y.data() + int64_t{f} * ld_ + oh * plane_w_;
          for (int ow = 0; ow < ow_n; ++ow) *o++ = src[ow] + b;
        }
      }
    }
  });
}

// With Y = A W + 1 b^T per sample: dW = sum_i A_i^T dY_i, db = sum_i
// colsum(dY_i), dA_i = dY_i W^T, and dX_i = col2im(dA_i).
template <typename T>
void Conv2D<T>::Backward(const T* /*in*/, const T* /*out*/, const T* grad_out,
                         int n, T* grad_in, ThreadPool* pool) {
  const int threads = NumThreads(pool);
  EnsureScratch(threads);
  XG_CHECK(batch_planes_.size() >=
           size_t{static_cast<size_t>(n)} * PlanesSize())
      << "Conv2D::Backward without a Forward of the batch";
  const size_t planes_size = PlanesSize();
  const int64_t in_size = this->input_shape().size();
  const int64_t out_size = this->output_shape().size();
  const int oh_n = this->output_shape().h;
  const int ow_n = this->output_shape().w;
  constexpr bool kDirect = std::is_same_v<T, float>;
  ConstMatrixMapT<T> w(weight_, patch_, filters_);
  for (Scratch& s : scratch_) {
    std::fill(s.dweight.begin(), s.dweight.end(), T(0));
    std::fill(s.dbias.begin(), s.dbias.end(), T(0));
    std::fill(s.dw_lanes.begin(), s.dw_lanes.end(), T(0));
  }
  ForRange(pool, n, [&](int begin, int end, int thread) {
    Scratch& s = scratch_[thread];
    MatrixMapT<T> a(s.patches.data(), padded_, patch_);
    MatrixMapT<T> da(s.dpatches.data(), padded_, patch_);
    Eigen::Map<MatrixT<T>, 0, Eigen::OuterStride<>> dy(
        s.dy.data(), padded_, filters_, Eigen::OuterStride<>(ld_));
    MatrixMapT<T> dw(s.dweight.data(), patch_, filters_);
    for (int i = begin; i < end; ++i) {
      // The phase planes of this input, kept by Forward (same in and n).
      const T* planes = batch_planes_.data() + i * planes_size;
      // dY on the padded grid; the discarded positions stay zero.
      const T* g = grad_out + i * out_size;
      for (int f = 0; f < filters_; ++f) {
        T sum = 0;
        for (int oh = 0; oh < oh_n; ++oh) {
          T* dst = s.dy.data() + int64_t{f} * ld_ + oh * plane_w_;
          for (int ow = 0; ow < ow_n; ++ow) {
            dst[ow] = *g;
            sum += *g++;
          }
        }
        s.dbias[f] += sum;
      }
      if constexpr (kDirect) {
        for (int k0 = 0; k0 < patch_; k0 += 2) {
          const bool pair = k0 + 1 < patch_;
          for (int f0 = 0; f0 < filters_; f0 += kFilterBlock) {
            const int fb = std::min(kFilterBlock, filters_ - f0);
            (pair ? kGradFns<2> : kGradFns<1>)[fb - 1](
                planes, slice_offsets_.data(), k0, s.dy.data(), ld_, filters_,
                f0, s.dw_lanes.data());
          }
        }
      } else {
        Im2Col(planes, s.patches.data());
        dw.noalias() += a.transpose() * dy;
      }
      if (grad_in != nullptr) {
        da.noalias() = dy * w.transpose();
        Col2Im(s.dpatches.data(), s.dplanes.data());
        FromPlanes(s.dplanes.data(), grad_in + i * in_size);
      }
    }
    if constexpr (kDirect) {
      // Lane sums -> dweight (K x F column-major), once per batch.
      for (int k = 0; k < patch_; ++k) {
        for (int f = 0; f < filters_; ++f) {
          const T* l = s.dw_lanes.data() + (int64_t{k} * filters_ + f) * kLanes;
          T sum = 0;
          for (int j = 0; j < kLanes; ++j) sum += l[j];
          s.dweight[int64_t{f} * patch_ + k] = sum;
        }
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
