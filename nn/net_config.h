// Architecture of the Q- and P-networks: a stack of convolutions, then one
// hidden dense layer and a head (Portugal et al. 2022 / andywu0913 by
// default):
//
//   input C x S x S (stacked grayscale frames in [0, 1], oldest first)
//   -> for each conv i: F_i@k_i x k_i stride s_i -> ReLU [-> maxpool 2x2]
//   -> flatten [-> append extra_inputs side values] -> fc1 (hidden) -> ReLU
//   [-> append the side values again, with extras_to_head] -> head
//
// head: Dense(actions) with a linear output (Q) or a sigmoid (P). With
// dueling, Dense(1 + actions) followed by q = v + adv - mean(adv) (linear
// head only). extra_inputs are per-sample scalars given beside the image
// (e.g. the fraction of the episode's time left, for a time-aware P) and
// concatenated to the flattened conv features; extras_to_head also gives
// them to the head, a linear path from each side value to each output's
// logit that fc1's ReLU units need not learn to carry. Defaults are the
// paper's: 3x96x96 -> 6@7x7/3, pool -> 12@4x4/1, pool -> 216 -> 12, about 98.2k
// parameters.
#ifndef XGDRL_NN_NET_CONFIG_H_
#define XGDRL_NN_NET_CONFIG_H_

#include <cstdint>
#include <string>
#include <vector>

#include "common/status.h"

namespace xgdrl::nn {

enum class HeadKind { kLinear, kSigmoid };

struct ConvSpec {
  int filters = 0;
  int kernel = 0;
  int stride = 1;
  bool pool = false;  // 2x2 max pool after the ReLU
  bool operator==(const ConvSpec& o) const {
    return filters == o.filters && kernel == o.kernel && stride == o.stride &&
           pool == o.pool;
  }
};

struct NetConfig {
  int in_channels = 3;
  int in_size = 96;  // square input, pixels
  std::vector<ConvSpec> convs = {{6, 7, 3, true}, {12, 4, 1, true}};
  int hidden = 216;
  int extra_inputs = 0;         // side scalars appended before fc1
  bool extras_to_head = false;  // and before the head (needs extra_inputs)
  int num_actions = 12;
  HeadKind head = HeadKind::kLinear;
  bool dueling = false;

  bool operator==(const NetConfig& o) const;
  bool operator!=(const NetConfig& o) const { return !(*this == o); }
  // "3x96x96 c6k7s3p c12k4s1p h216 a12 linear" (for messages and logs).
  std::string ToString() const;
  int64_t input_size() const {
    return int64_t{in_channels} * in_size * in_size;
  }
};

// The paper's Q-network (linear head) and P-network (sigmoid head).
NetConfig PaperQConfig();
NetConfig PaperPConfig();
// The Nature-DQN body (Mnih et al. 2015) on our input: 32@8x8/4 ->
// 64@4x4/2 -> 64@3x3/1 -> 512 (linear head; about 2.2M parameters at
// 4x96x96).
NetConfig NatureQConfig();

// Spatial size after conv i (and its pool), for i in [0, convs.size()).
// REQUIRES: ValidateNetConfig(config) is ok.
int ConvOutputSize(const NetConfig& config, size_t i);

// InvalidArgument if there is no conv, a size is not positive, a layer's
// input is smaller than its kernel or pool window, or dueling is combined
// with a sigmoid head.
Status ValidateNetConfig(const NetConfig& config);

// The time-aware success network's side input: the fraction of the
// episode's frames left after `agent_step` agent steps of `frame_skip`
// frames, in [0, 1] (1 when max_frames is 0). The one definition the learner
// trains with and the explainer and evaluator query with.
float TimeLeftFraction(uint32_t agent_step, uint32_t frame_skip,
                       uint32_t max_frames);

}  // namespace xgdrl::nn

#endif  // XGDRL_NN_NET_CONFIG_H_
