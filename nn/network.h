// The Q- / P-network: a fixed layer stack (nn/net_config.h) with contiguous
// parameter and gradient buffers, batched inference and loss gradients.
//
// Inputs: `states` holds n samples back to back, each C x S x S floats in
// channel-major order (frame, row, column), values in [0, 1].
// Outputs: num_actions x n column-major (one column of Q or P values per
// sample), i.e. n rows of num_actions values back to back.
//
// Buffers grow to the largest batch seen and are reused, so steady-state
// Forward/ComputeGradients calls do not allocate.
//
// Thread safety: not thread-safe; use one network from one thread. The
// optional ThreadPool (borrowed, must outlive the network or be reset) splits
// each call's work; num_threads = 1 or no pool runs on the calling thread.
//
// T is float for production; double exists for gradient checks.
#ifndef XGDRL_NN_NETWORK_H_
#define XGDRL_NN_NETWORK_H_

#include <cstdint>
#include <memory>
#include <vector>

#include "common/status.h"
#include "nn/layer.h"
#include "nn/layers/activations.h"
#include "nn/loss.h"
#include "nn/net_config.h"
#include "nn/thread_pool.h"
#include "nn/types.h"

namespace xgdrl::nn {

// One training batch; all pointers borrowed for the call.
template <typename T>
struct TrainBatchT {
  const T* states = nullptr;  // n x input_size values, or null: state_bytes
  const int32_t* actions = nullptr;  // n, taken action index
  const T* targets = nullptr;        // n, regression target for that action
  const T* weights = nullptr;        // n importance weights, or null (= 1)
  int n = 0;
  const T* extras = nullptr;  // n x extra_inputs side values (if configured)
  // Instead of states (exactly one is set): n x input_size bytes, each
  // standing for byte * (1 / 255.f) (see ForwardBytes).
  const uint8_t* state_bytes = nullptr;
};

template <typename T>
class NetworkT {
 public:
  // Builds the stack and draws Glorot-uniform weights (zero biases) from
  // seed; the same (config, seed) gives bit-identical parameters.
  static StatusOr<std::unique_ptr<NetworkT>> Create(const NetConfig& config,
                                                    uint64_t seed);

  NetworkT(const NetworkT&) = delete;
  NetworkT& operator=(const NetworkT&) = delete;

  const NetConfig& config() const { return config_; }
  int64_t input_size() const { return config_.input_size(); }
  int num_actions() const { return config_.num_actions; }

  // Borrowed; null = single-threaded on the caller.
  void set_thread_pool(ThreadPool* pool) { pool_ = pool; }

  // REQUIRES: n >= 1; extras (n x extra_inputs, sample-major) not null iff
  // config().extra_inputs > 0. Returns a view of the outputs, valid until
  // the next Forward or ComputeGradients on this network.
  ConstMatrixMapT<T> Forward(const T* states, int n, const T* extras = nullptr);
  // Forward on 8-bit states: each byte b stands for b * (1 / 255.f), as the
  // learner's frames do. Bitwise the Forward of those values; the first
  // layer (a Conv2D) reads the bytes directly.
  ConstMatrixMapT<T> ForwardBytes(const uint8_t* states, int n,
                                  const T* extras = nullptr);

  // Forward on batch.states, then the gradient of
  //   L = (1/n) sum_i w_i loss(y_i[a_i], target_i)
  // w.r.t. every parameter (written to the gradient buffers; only the taken
  // action's output receives a gradient). With a sigmoid head and BCE the
  // loss is evaluated from the logit (stable, gradient p - t). Writes
  // td_errors[i] = target_i - y_i[a_i] if td_errors is not null. Returns L.
  // InvalidArgument on n < 1, an action out of range, or a non-finite
  // target/weight.
  StatusOr<T> ComputeGradients(const TrainBatchT<T>& batch,
                               const LossConfig& loss, T* td_errors);

  // Named views of every parameter, in a fixed order (conv1/weight,
  // conv1/bias, conv2/..., fc1/..., head/...). Views into the flat buffers.
  const std::vector<ParamView<T>>& params() const { return params_; }
  int64_t num_params() const { return static_cast<int64_t>(values_.size()); }
  VectorMapT<T> flat_params() {
    return VectorMapT<T>(values_.data(), num_params());
  }
  ConstVectorMapT<T> flat_params() const {
    return ConstVectorMapT<T>(values_.data(), num_params());
  }
  VectorMapT<T> flat_grads() {
    return VectorMapT<T>(grads_.data(), num_params());
  }

  // Target networks: copy every parameter. REQUIRES: same config.
  void CopyParamsFrom(const NetworkT& other);
  // Polyak averaging: theta <- (1 - tau) theta + tau theta_other.
  // REQUIRES: same config, 0 < tau <= 1.
  void SoftUpdateFrom(const NetworkT& other, T tau);

  // The layers in order (for tests and tools).
  const std::vector<std::unique_ptr<Layer<T>>>& layers() const {
    return layers_;
  }

 private:
  explicit NetworkT(const NetConfig& config);
  void Init(uint64_t seed);
  void Reserve(int n);
  // Checks n and the extras, hands the extras to their layers, sizes the
  // buffers.
  void PrepareForward(int n, const T* extras);
  // Layers 1.. on layer 0's output.
  ConstMatrixMapT<T> ForwardRest(int n);

  NetConfig config_;
  ThreadPool* pool_ = nullptr;
  std::vector<std::unique_ptr<Layer<T>>> layers_;
  // In layers_: before fc1 when extra_inputs > 0, and before the head with
  // extras_to_head.
  std::vector<AppendInputs<T>*> appends_;
  std::vector<ParamSpec> specs_;  // parallel to params_
  std::vector<ParamView<T>> params_;
  AlignedVector<T> values_;
  AlignedVector<T> grads_;
  int capacity_ = 0;                         // batch the buffers are sized for
  std::vector<AlignedVector<T>> acts_;       // output of layer i
  std::vector<AlignedVector<T>> act_grads_;  // d loss / d output of layer i
};

using Network = NetworkT<float>;
using TrainBatch = TrainBatchT<float>;

}  // namespace xgdrl::nn

#endif  // XGDRL_NN_NETWORK_H_
