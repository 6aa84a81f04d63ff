// 2-D convolution, valid padding, square kernel and stride.
//
// Input C x H x W, output F x OH x OW with OH = (H - k) / stride + 1 (floor).
// Parameters: "weight" {F, C, k, k} (row-major, PyTorch order; not Keras'
// {k, k, C, F}) and "bias" {F}.
//
// Computed per sample as one GEMM. The input is split into s*s phase planes
// of PH x PW = ceil(H/s) x ceil(W/s) (space-to-depth: plane (c, ph, pw) holds
// x[c][s*i + ph][s*j + pw]), which turns the strided convolution into a
// stride-1 one. Output positions are enumerated on a padded grid of OH x PW
// (columns ow >= OW are discarded), so column (c, kh, kw) of the patch
// matrix A is one contiguous slice of plane (c, kh % s, kw % s) starting at
// (kh / s) * PW + kw / s. Y = A W (A: OH*PW x C*k*k, W viewed as C*k*k x F
// column-major) is then already channel-major. Forward keeps every sample's
// phase planes (n x ~1.1 input sizes) for Backward, which per the Layer
// contract gets the same input; A is rebuilt in Backward from them.
//
// The float forward pass skips A: a register-blocked kernel (blocks of two
// float vectors of positions x up to 8 filters on AVX-512, 6 below it)
// reads the K slices in place and accumulates Y directly, saving the
// im2col copy and the GEMM's packing of A. The float weight gradient
// likewise reads the slices in place, keeping one vector of lane partial
// sums per weight that is reduced once per batch. The vector is the
// target's widest (16, 8 or 4 floats), so float results depend on it. The input
// gradient (dA = dY W^T, col2im) and the double instantiation use GEMMs.
#ifndef XGDRL_NN_LAYERS_CONV2D_H_
#define XGDRL_NN_LAYERS_CONV2D_H_

#include <vector>

#include "nn/layer.h"

namespace xgdrl::nn {

template <typename T>
class Conv2D : public Layer<T> {
 public:
  // REQUIRES: kernel <= in.h, kernel <= in.w, stride >= 1, filters >= 1.
  Conv2D(std::string name, Shape in, int filters, int kernel, int stride);

  std::vector<ParamSpec> param_specs() const override;
  void BindParams(const std::vector<T*>& values,
                  const std::vector<T*>& grads) override;
  void Forward(const T* in, int n, T* out, ThreadPool* pool) override;
  // Bytes are turned into values while the phase planes are built, so the
  // float input is never materialised (a quarter of the input's memory
  // traffic).
  bool ForwardBytes(const uint8_t* in, int n, T* out,
                    ThreadPool* pool) override;
  void Backward(const T* in, const T* out, const T* grad_out, int n, T* grad_in,
                ThreadPool* pool) override;

  static Shape OutputShape(Shape in, int filters, int kernel, int stride);

 private:
  struct Scratch {
    AlignedVector<T> dplanes;   // gradient w.r.t. the phase planes
    AlignedVector<T> patches;   // A: Q x K, Q = OH * PW
    AlignedVector<T> dpatches;  // dA: Q x K
    AlignedVector<T> y;         // Y on the padded grid: Q x F
    AlignedVector<T> dy;        // dY, Q x F with stride ld_; 0 where discarded
    AlignedVector<T> dw_lanes;  // float path: K x F x kLanes partial sums
    AlignedVector<T> dweight;   // K x F partial sum
    AlignedVector<T> dbias;     // F partial sum
    AlignedVector<T> row_values;  // one input row of bytes made values
  };
  // Src: T, or uint8_t (value byte * (1 / 255.f)); row_values: room for
  // one input row (used for bytes).
  template <typename Src>
  void ToPlanes(const Src* in, T* planes, T* row_values) const;
  template <typename Src>
  void ForwardFrom(const Src* in, int n, T* out, ThreadPool* pool);
  void FromPlanes(const T* planes, T* grad_in) const;
  void Im2Col(const T* planes, T* patches) const;
  void Col2Im(const T* dpatches, T* planes) const;
  void EnsureScratch(int threads);
  // Room for the phase planes of n samples (zero where ToPlanes never
  // writes); sample i's are at batch_planes_.data() + i * PlanesSize().
  void EnsureBatchPlanes(int n);
  size_t PlanesSize() const;
  void DirectForward(const T* planes, const T* weight_kf, T* y) const;

  const int filters_;
  const int kernel_;
  const int stride_;
  const int patch_;    // K = C * k * k
  const int plane_h_;  // phase plane size: ceil(H / stride)
  const int plane_w_;  // ... ceil(W / stride); also the padded row length
  const int padded_;   // Q = OH * PW padded output positions
  const int ld_;       // Q rounded up to the direct kernel's block (32)
  std::vector<int64_t> slice_offsets_;  // start of column k in the planes
  AlignedVector<T> weight_kf_;          // weight as K x F row-major
  AlignedVector<T> batch_planes_;       // the last Forward's phase planes
  T* weight_ = nullptr;
  T* bias_ = nullptr;
  T* dweight_ = nullptr;
  T* dbias_ = nullptr;
  std::vector<Scratch> scratch_;
};

}  // namespace xgdrl::nn

#endif  // XGDRL_NN_LAYERS_CONV2D_H_
