#include "nn/init.h"

#include <algorithm>
#include <cmath>
#include <random>

namespace xgdrl::nn {

template <typename T>
void GlorotUniform(const ParamSpec& spec, uint64_t seed, T* out) {
  const int64_t n = spec.size();
  if (spec.fan_in + spec.fan_out == 0) {
    std::fill(out, out + n, T(0));
    return;
  }
  const double limit = std::sqrt(6.0 / (spec.fan_in + spec.fan_out));
  std::mt19937_64 rng(seed);
  for (int64_t i = 0; i < n; ++i) {
    const double u = static_cast<double>(rng() >> 11) * 0x1.0p-53;  // [0, 1)
    out[i] = static_cast<T>((2.0 * u - 1.0) * limit);
  }
}

template void GlorotUniform<float>(const ParamSpec&, uint64_t, float*);
template void GlorotUniform<double>(const ParamSpec&, uint64_t, double*);

}  // namespace xgdrl::nn
