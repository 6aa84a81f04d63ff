// Deterministic parameter initialisation.
//
// Glorot (Xavier) uniform as in Keras: U(-l, l) with l = sqrt(6 / (fan_in +
// fan_out)); for a conv, fan_in = C*k*k and fan_out = F*k*k. Biases (fan 0)
// are zero. Draws come from std::mt19937_64 turned into floats by bit
// arithmetic (not std::uniform_real_distribution, whose output is
// implementation-defined), so a seed gives the same weights everywhere.
#ifndef XGDRL_NN_INIT_H_
#define XGDRL_NN_INIT_H_

#include <cstdint>

#include "nn/types.h"

namespace xgdrl::nn {

// Fills out[0, spec.size()) from the stream seeded with seed.
template <typename T>
void GlorotUniform(const ParamSpec& spec, uint64_t seed, T* out);

}  // namespace xgdrl::nn

#endif  // XGDRL_NN_INIT_H_
