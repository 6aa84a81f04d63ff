// Reverb's SampleToInsertRatio rate limiter (reverb/cc/rate_limiter.h),
// without the blocking: callers ask CanInsert/CanSample and wait themselves
// (the replay service answers RETRY_LATER or holds a sample request).
//
// error = inserts * samples_per_insert - samples, compared with
// offset = samples_per_insert * min_size_to_sample:
//   inserts are allowed while the table holds <= min_size_to_sample items
//   after the insert, or while error - offset <= +error_buffer afterwards;
//   samples need size >= min_size_to_sample and error - offset >=
//   -error_buffer after sampling.
// samples_per_insert = 0 disables the ratio (MinSize only).
// Not thread-safe.
#ifndef XGDRL_REPLAY_RATE_LIMITER_H_
#define XGDRL_REPLAY_RATE_LIMITER_H_

#include <cstdint>

namespace xgdrl::replay {

class RateLimiter {
 public:
  // REQUIRES: samples_per_insert >= 0; error_buffer >= max(1, spi) if spi > 0.
  RateLimiter(double samples_per_insert, uint64_t min_size_to_sample,
              double error_buffer);

  // `size` is the table's current item count.
  bool CanInsert(uint64_t size, uint64_t num_inserts) const;
  bool CanSample(uint64_t size, uint64_t num_samples) const;
  // Largest single insert the limiter can ever admit once warmed up.
  uint64_t MaxInsertBatch() const;

  void RecordInsert(uint64_t n) { inserts_ += n; }
  void RecordSample(uint64_t n) { samples_ += n; }
  // For checkpoint restore.
  void Restore(uint64_t inserts, uint64_t samples) {
    inserts_ = inserts;
    samples_ = samples;
  }

  uint64_t inserts() const { return inserts_; }
  uint64_t samples() const { return samples_; }
  // (inserts * spi - samples) - offset: the drift the buffer bounds.
  double Error() const;

 private:
  double samples_per_insert_;
  uint64_t min_size_to_sample_;
  double error_buffer_;
  uint64_t inserts_ = 0;
  uint64_t samples_ = 0;
};

}  // namespace xgdrl::replay

#endif  // XGDRL_REPLAY_RATE_LIMITER_H_
