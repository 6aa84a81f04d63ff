// Item selectors used as the table's sampler (Reverb's ItemSelector idea):
// slots 0..capacity-1 hold items; the table tells the selector which slots
// are live and with what raw priority. Not thread-safe.
#ifndef XGDRL_REPLAY_SELECTORS_H_
#define XGDRL_REPLAY_SELECTORS_H_

#include <cstddef>
#include <cstdint>
#include <memory>
#include <random>

namespace xgdrl::replay {

class Sampler {
 public:
  struct Pick {
    size_t slot;
    double probability;  // of drawing this slot in one draw
  };
  virtual ~Sampler() = default;
  // Inserts or updates a live slot. priority is raw (>= 0, finite).
  virtual void Set(size_t slot, double priority) = 0;
  // REQUIRES: slot is live.
  virtual void Remove(size_t slot) = 0;
  virtual size_t size() const = 0;
  // One draw with replacement. REQUIRES: size() > 0.
  virtual Pick Sample(std::mt19937_64* rng) const = 0;
  // The smallest non-zero single-draw probability over live slots (for
  // importance weight normalisation). REQUIRES: size() > 0.
  virtual double MinProbability() const = 0;
};

// Every live slot equally likely.
std::unique_ptr<Sampler> MakeUniformSampler(size_t capacity);
// P(i) = p_i^alpha / sum_j p_j^alpha (sum tree). A zero-priority item is
// never drawn unless all are zero, then the choice is uniform.
std::unique_ptr<Sampler> MakePrioritizedSampler(size_t capacity, double alpha);

}  // namespace xgdrl::replay

#endif  // XGDRL_REPLAY_SELECTORS_H_
