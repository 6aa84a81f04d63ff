// 2-D convolution, valid padding, square kernel and stride.
//
// Input C x H x W, output F x OH x OW with OH = (H - k) / stride + 1 (floor).
// Parameters: "weight" {F, C, k, k} (row-major, PyTorch order; not Keras'
// {k, k, C, F}) and "bias" {F}. Computed per sample as an im2col GEMM: the
// patch matrix A (OH*OW x C*k*k, column-major) times the weight viewed as a
// C*k*k x F column-major matrix gives the output directly in channel-major
// layout. For stride s > 1 the input is first split into s*s phase planes
// (space-to-depth: plane (ph, pw) holds x[s*i + ph][s*j + pw]), so every
// im2col row is a contiguous copy. A is rebuilt in Backward instead of being
// kept, so the layer holds only per-thread scratch (one A, one dA, partial
// gradients per thread).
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
  void Backward(const T* in, const T* out, const T* grad_out, int n, T* grad_in,
                ThreadPool* pool) override;

  static Shape OutputShape(Shape in, int filters, int kernel, int stride);

 private:
  struct Scratch {
    AlignedVector<T> patches;   // P x K
    AlignedVector<T> dpatches;  // P x K
    AlignedVector<T> dweight;   // K x F
    AlignedVector<T> dbias;     // F
    AlignedVector<T> planes;    // stride > 1: C*s*s phase planes
  };
  // Builds A for one sample; uses s.planes when stride > 1.
  void Im2Col(const T* in, Scratch& s) const;
  void Col2Im(const T* dpatches, T* grad_in) const;
  void EnsureScratch(int threads);

  const int filters_;
  const int kernel_;
  const int stride_;
  const int positions_;  // P = OH * OW
  const int patch_;      // K = C * k * k
  const int plane_h_;    // phase plane size: ceil(H / stride)
  const int plane_w_;
  T* weight_ = nullptr;
  T* bias_ = nullptr;
  T* dweight_ = nullptr;
  T* dbias_ = nullptr;
  std::vector<Scratch> scratch_;
};

}  // namespace xgdrl::nn

#endif  // XGDRL_NN_LAYERS_CONV2D_H_
