// NumPy-compatible random numbers: SeedSequence + PCG64 + Generator.uniform.
//
// Gymnasium seeds CarRacing with np.random.Generator(PCG64(SeedSequence(s)))
// and draws Generator.uniform(low, high). This module reproduces that stream
// bit for bit (numpy >= 1.17), so a C++ track for seed s is Gymnasium's track
// for seed s:
//
//   NumpyGenerator rng(0);
//   double u = rng.Uniform(0.0, 1.0);   // ==
//   np.random.default_rng(0).uniform()
//
// Only non-negative integer seeds that fit in 64 bits are supported (numpy
// splits them into little-endian uint32 words; 0 is the single word [0]).
// Not thread-safe; cheap to copy (copies continue the same stream).
#ifndef XGDRL_ENV_NUMPY_RNG_H_
#define XGDRL_ENV_NUMPY_RNG_H_

#include <array>
#include <cstdint>
#include <vector>

namespace xgdrl::env {

// numpy.random.SeedSequence(seed) with the default pool size 4 and no spawn
// key.
class SeedSequence {
 public:
  explicit SeedSequence(uint64_t seed);

  // SeedSequence.generate_state(n_words, np.uint32).
  std::vector<uint32_t> GenerateState32(int n_words) const;
  // SeedSequence.generate_state(n_words, np.uint64): pairs of uint32 words,
  // low word first.
  std::vector<uint64_t> GenerateState64(int n_words) const;

  const std::array<uint32_t, 4>& pool() const { return pool_; }

 private:
  std::array<uint32_t, 4> pool_;
};

// numpy.random.PCG64: 128-bit LCG, XSL-RR 64-bit output, step then output.
class Pcg64 {
 public:
  explicit Pcg64(const SeedSequence& seq);
  uint64_t NextUint64();
  // 53-bit double in [0, 1): (NextUint64() >> 11) * 2^-53.
  double NextDouble();

 private:
  unsigned __int128 state_ = 0;
  unsigned __int128 inc_ = 0;
};

// The subset of numpy.random.Generator used by CarRacing.
class NumpyGenerator {
 public:
  explicit NumpyGenerator(uint64_t seed) : bits_(SeedSequence(seed)) {}
  // Generator.uniform(low, high) = low + (high - low) * random().
  double Uniform(double low, double high) {
    return low + (high - low) * bits_.NextDouble();
  }
  uint64_t NextUint64() { return bits_.NextUint64(); }

 private:
  Pcg64 bits_;
};

}  // namespace xgdrl::env

#endif  // XGDRL_ENV_NUMPY_RNG_H_
