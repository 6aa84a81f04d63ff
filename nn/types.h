// Basic types of the nn module: activation matrices and parameter views.
//
// Layout: a batch of activations is a column-major matrix with one column per
// sample (rows = the sample's features). A convolutional activation of shape
// C x H x W is stored channel-major inside its column (index (c*H + h)*W + w),
// so a batch is NCHW in memory and "flatten" is free.
#ifndef XGDRL_NN_TYPES_H_
#define XGDRL_NN_TYPES_H_

#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <vector>

namespace xgdrl::nn {

// Buffers are 64-byte aligned (Eigen::aligned_allocator): Eigen's
// vectorised reductions peel a data-dependent prefix on unaligned data, so
// with malloc's alignment the same inputs could give different bits from run
// to run. Aligned bases make every result a function of the inputs only.
template <typename T>
using AlignedVector = std::vector<T, Eigen::aligned_allocator<T>>;

template <typename T>
using MatrixT = Eigen::Matrix<T, Eigen::Dynamic, Eigen::Dynamic>;  // col-major
template <typename T>
using VectorT = Eigen::Matrix<T, Eigen::Dynamic, 1>;
template <typename T>
using MatrixMapT = Eigen::Map<MatrixT<T>>;
template <typename T>
using ConstMatrixMapT = Eigen::Map<const MatrixT<T>>;
template <typename T>
using VectorMapT = Eigen::Map<VectorT<T>>;
template <typename T>
using ConstVectorMapT = Eigen::Map<const VectorT<T>>;

// Shape of one sample's activation: channels x height x width. A feature
// vector of length F is {F, 1, 1}.
struct Shape {
  int c = 0;
  int h = 1;
  int w = 1;
  int64_t size() const { return int64_t{c} * h * w; }
  bool operator==(const Shape& o) const {
    return c == o.c && h == o.h && w == o.w;
  }
  std::string ToString() const;
};

// Declares one parameter tensor of a layer. The name is local to the layer
// ("weight", "bias"); the network prefixes the layer name ("conv1/weight").
struct ParamSpec {
  std::string name;
  std::vector<int> shape;  // row-major dims, e.g. {out, in, kh, kw}
  int fan_in = 0;          // for Glorot initialisation; 0 for biases
  int fan_out = 0;
  int64_t size() const {
    int64_t s = 1;
    for (int d : shape) s *= d;
    return s;
  }
};

// A named, flat view of one parameter and its gradient. Both point into the
// owning network's contiguous buffers; valid as long as the network lives.
template <typename T>
struct ParamView {
  std::string name;  // stable id, e.g. "conv1/weight"; keys optimizer state
  std::vector<int> shape;
  T* value = nullptr;
  T* grad = nullptr;
  int64_t size = 0;
};

}  // namespace xgdrl::nn

#endif  // XGDRL_NN_TYPES_H_
