// Deterministic seed derivation. Seeds are derived from (run seed, ids...),
// never drawn from the clock or std::random_device.
#ifndef XGDRL_COMMON_SEED_H_
#define XGDRL_COMMON_SEED_H_

#include <cstdint>
#include <initializer_list>

namespace xgdrl {

// SplitMix64 finaliser: a bijective 64-bit mix with good avalanche.
constexpr uint64_t MixSeed(uint64_t x) {
  x += 0x9E3779B97F4A7C15ull;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
  return x ^ (x >> 31);
}

// DeriveSeed(run_seed, {actor_id, env_index}) -> independent stream seed.
// Different id lists give unrelated seeds; the same list, the same seed.
constexpr uint64_t DeriveSeed(uint64_t base,
                              std::initializer_list<uint64_t> ids) {
  uint64_t s = MixSeed(base);
  for (uint64_t id : ids) s = MixSeed(s ^ MixSeed(id + 0x632BE59BD9B4E019ull));
  return s;
}

}  // namespace xgdrl

#endif  // XGDRL_COMMON_SEED_H_
