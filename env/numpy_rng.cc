#include "env/numpy_rng.h"

#include <cstddef>

namespace xgdrl::env {
namespace {

// Constants of numpy/random/bit_generator.pyx.
constexpr uint32_t kInitA = 0x43b0d7e5;
constexpr uint32_t kMultA = 0x931e8875;
constexpr uint32_t kInitB = 0x8b51f9dd;
constexpr uint32_t kMultB = 0x58f38ded;
constexpr uint32_t kMixMultL = 0xca01f9dd;
constexpr uint32_t kMixMultR = 0x4973f715;
constexpr int kXShift = 16;

uint32_t HashMix(uint32_t value, uint32_t* hash_const) {
  value ^= *hash_const;
  *hash_const *= kMultA;
  value *= *hash_const;
  value ^= value >> kXShift;
  return value;
}

uint32_t Mix(uint32_t x, uint32_t y) {
  uint32_t result = kMixMultL * x - kMixMultR * y;
  result ^= result >> kXShift;
  return result;
}

constexpr unsigned __int128 Make128(uint64_t high, uint64_t low) {
  return (static_cast<unsigned __int128>(high) << 64) | low;
}

// PCG_DEFAULT_MULTIPLIER_128 of numpy's pcg64.h.
constexpr unsigned __int128 kPcgMultiplier =
    Make128(2549297995355413924ULL, 4865540595714422341ULL);

}  // namespace

SeedSequence::SeedSequence(uint64_t seed) {
  // _int_to_uint32_array: little-endian 32-bit words, [0] for 0.
  std::vector<uint32_t> entropy;
  if (seed == 0) entropy.push_back(0);
  while (seed > 0) {
    entropy.push_back(static_cast<uint32_t>(seed & 0xFFFFFFFFu));
    seed >>= 32;
  }
  uint32_t hash_const = kInitA;
  const size_t n = pool_.size();
  for (size_t i = 0; i < n; ++i) {
    pool_[i] = HashMix(i < entropy.size() ? entropy[i] : 0, &hash_const);
  }
  for (size_t src = 0; src < n; ++src) {
    for (size_t dst = 0; dst < n; ++dst) {
      if (src != dst) {
        pool_[dst] = Mix(pool_[dst], HashMix(pool_[src], &hash_const));
      }
    }
  }
  for (size_t src = n; src < entropy.size(); ++src) {
    for (size_t dst = 0; dst < n; ++dst) {
      pool_[dst] = Mix(pool_[dst], HashMix(entropy[src], &hash_const));
    }
  }
}

std::vector<uint32_t> SeedSequence::GenerateState32(int n_words) const {
  std::vector<uint32_t> state(n_words);
  uint32_t hash_const = kInitB;
  for (int i = 0; i < n_words; ++i) {
    uint32_t v = pool_[i % pool_.size()];
    v ^= hash_const;
    hash_const *= kMultB;
    v *= hash_const;
    v ^= v >> kXShift;
    state[i] = v;
  }
  return state;
}

std::vector<uint64_t> SeedSequence::GenerateState64(int n_words) const {
  const std::vector<uint32_t> words = GenerateState32(2 * n_words);
  std::vector<uint64_t> state(n_words);
  for (int i = 0; i < n_words; ++i) {
    state[i] = static_cast<uint64_t>(words[2 * i]) |
               (static_cast<uint64_t>(words[2 * i + 1]) << 32);
  }
  return state;
}

Pcg64::Pcg64(const SeedSequence& seq) {
  // PCG64._seed_seq -> pcg64_set_seed(seed = val[0:2], inc = val[2:4]), each
  // pair as (high, low), then pcg_setseq_128_srandom_r.
  const std::vector<uint64_t> v = seq.GenerateState64(4);
  const unsigned __int128 init_state = Make128(v[0], v[1]);
  const unsigned __int128 init_seq = Make128(v[2], v[3]);
  state_ = 0;
  inc_ = (init_seq << 1u) | 1u;
  state_ = state_ * kPcgMultiplier + inc_;
  state_ += init_state;
  state_ = state_ * kPcgMultiplier + inc_;
}

uint64_t Pcg64::NextUint64() {
  state_ = state_ * kPcgMultiplier + inc_;
  const uint64_t high = static_cast<uint64_t>(state_ >> 64);
  const uint64_t low = static_cast<uint64_t>(state_);
  const uint64_t x = high ^ low;
  const unsigned rot = static_cast<unsigned>(state_ >> 122);
  return (x >> rot) | (x << ((64u - rot) & 63u));
}

double Pcg64::NextDouble() {
  return static_cast<double>(NextUint64() >> 11) * (1.0 / 9007199254740992.0);
}

}  // namespace xgdrl::env
