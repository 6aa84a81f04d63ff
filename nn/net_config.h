// Architecture of the Q- and P-networks (Portugal et al. 2022 / andywu0913):
//
//   input C x S x S (stacked grayscale frames in [0, 1], oldest first)
//   -> conv1 F1@k1xk1 stride s1 -> ReLU -> maxpool 2x2
//   -> conv2 F2@k2xk2 stride s2 -> ReLU -> maxpool 2x2
//   -> flatten -> fc1 (hidden) -> ReLU -> head
//
// head: Dense(actions) with a linear output (Q) or a sigmoid (P). With
// dueling, Dense(1 + actions) followed by q = v + adv - mean(adv) (linear
// head only). Defaults are the paper's: 3x96x96 -> 6@7x7/3 -> 12@4x4/1 ->
// 216 -> 12, about 98.2k parameters.
#ifndef XGDRL_NN_NET_CONFIG_H_
#define XGDRL_NN_NET_CONFIG_H_

#include <string>

#include "common/status.h"

namespace xgdrl::nn {

enum class HeadKind { kLinear, kSigmoid };

struct NetConfig {
  int in_channels = 3;
  int in_size = 96;  // square input, pixels
  int conv1_filters = 6;
  int conv1_kernel = 7;
  int conv1_stride = 3;
  int conv2_filters = 12;
  int conv2_kernel = 4;
  int conv2_stride = 1;
  int hidden = 216;
  int num_actions = 12;
  HeadKind head = HeadKind::kLinear;
  bool dueling = false;

  bool operator==(const NetConfig& o) const;
  bool operator!=(const NetConfig& o) const { return !(*this == o); }
  // "3x96x96 c6k7s3 c12k4s1 h216 a12 linear" (for messages and logs).
  std::string ToString() const;
  int64_t input_size() const {
    return int64_t{in_channels} * in_size * in_size;
  }
};

// The paper's Q-network (linear head) and P-network (sigmoid head).
NetConfig PaperQConfig();
NetConfig PaperPConfig();

// InvalidArgument if a size is not positive, a layer's input is smaller than
// its kernel or pool window, or dueling is combined with a sigmoid head.
Status ValidateNetConfig(const NetConfig& config);

}  // namespace xgdrl::nn

#endif  // XGDRL_NN_NET_CONFIG_H_
