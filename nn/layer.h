// The layer interface: a narrow forward/backward contract over batches.
//
// A layer maps a batch of inputs (input_shape().size() x n, one column per
// sample, see nn/types.h) to a batch of outputs. The network owns the
// activation buffers and passes them in; a layer keeps only what its
// Backward needs beyond its input and output (e.g. max-pool argmax indices)
// and its own scratch, which it grows on demand and reuses.
//
// Parameters live in buffers owned by the network: the layer declares them
// with param_specs() and receives pointers with BindParams(). Backward
// overwrites (does not accumulate into) the parameter gradients.
//
// Thread safety: none; one network = one thread of control. The ThreadPool
// (nullable = single-threaded) is used inside a call and not retained.
#ifndef XGDRL_NN_LAYER_H_
#define XGDRL_NN_LAYER_H_

#include <cstdint>
#include <string>
#include <vector>

#include "nn/thread_pool.h"
#include "nn/types.h"

namespace xgdrl::nn {

template <typename T>
class Layer {
 public:
  virtual ~Layer() = default;

  const std::string& name() const { return name_; }
  const Shape& input_shape() const { return input_shape_; }
  const Shape& output_shape() const { return output_shape_; }

  // Parameters in declaration order; empty for parameter-free layers.
  virtual std::vector<ParamSpec> param_specs() const { return {}; }
  // values[i]/grads[i] point to storage for param_specs()[i]; they must stay
  // valid for the layer's lifetime.
  virtual void BindParams(const std::vector<T*>& values,
                          const std::vector<T*>& grads) {
    (void)values;
    (void)grads;
  }

  // in: input_shape().size() x n; out: output_shape().size() x n.
  virtual void Forward(const T* in, int n, T* out, ThreadPool* pool) = 0;

  // Forward on byte inputs, each standing for the value byte * (1 / 255.f)
  // (8-bit pixels). Gives bitwise the Forward of those values. False (and
  // nothing done) if the layer does not take bytes; a layer that does must
  // not read `in` in the Backward after it (it is then null).
  virtual bool ForwardBytes(const uint8_t* in, int n, T* out,
                            ThreadPool* pool) {
    (void)in;
    (void)n;
    (void)out;
    (void)pool;
    return false;
  }

  // REQUIRES: the last Forward of this layer was on (in, n, out).
  // grad_out: d loss / d out. Writes the parameter gradients and, if grad_in
  // is not null, d loss / d in (the first layer skips it: its input is data).
  virtual void Backward(const T* in, const T* out, const T* grad_out, int n,
                        T* grad_in, ThreadPool* pool) = 0;

 protected:
  Layer(std::string name, Shape in, Shape out)
      : name_(std::move(name)), input_shape_(in), output_shape_(out) {}

 private:
  std::string name_;
  Shape input_shape_;
  Shape output_shape_;
};

// Runs fn(begin, end, thread) over [0, n) on pool, or inline if pool is null.
template <typename F>
void ForRange(ThreadPool* pool, int n, F&& fn) {
  if (pool == nullptr) {
    if (n > 0) fn(0, n, 0);
  } else {
    pool->ParallelRange(n, fn);
  }
}

inline int NumThreads(const ThreadPool* pool) {
  return pool == nullptr ? 1 : pool->num_threads();
}

}  // namespace xgdrl::nn

#endif  // XGDRL_NN_LAYER_H_
