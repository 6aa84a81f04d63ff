#include "replay/rate_limiter.h"

#include <algorithm>
#include <cmath>

#include "common/check.h"

namespace xgdrl::replay {

RateLimiter::RateLimiter(double samples_per_insert, uint64_t min_size_to_sample,
                         double error_buffer)
    : samples_per_insert_(samples_per_insert),
      min_size_to_sample_(min_size_to_sample),
      error_buffer_(error_buffer) {
  XG_CHECK(samples_per_insert >= 0) << samples_per_insert;
  XG_CHECK(samples_per_insert == 0 ||
           error_buffer >= std::max(1.0, samples_per_insert))
      << "error buffer " << error_buffer << " too small for "
      << samples_per_insert << " samples per insert";
}

double RateLimiter::Error() const {
  return static_cast<double>(inserts_) * samples_per_insert_ -
         static_cast<double>(samples_) -
         samples_per_insert_ * static_cast<double>(min_size_to_sample_);
}

bool RateLimiter::CanInsert(uint64_t size, uint64_t num_inserts) const {
  if (size + num_inserts <= min_size_to_sample_) return true;
  if (samples_per_insert_ == 0) return true;
  return Error() + static_cast<double>(num_inserts) * samples_per_insert_ <=
         error_buffer_;
}

bool RateLimiter::CanSample(uint64_t size, uint64_t num_samples) const {
  if (size < min_size_to_sample_) return false;
  if (samples_per_insert_ == 0) return true;
  return Error() - static_cast<double>(num_samples) >= -error_buffer_;
}

uint64_t RateLimiter::MaxInsertBatch() const {
  if (samples_per_insert_ == 0) return UINT64_MAX;
  // Samples can pull the error down to -buffer; an insert of n then needs
  // n * spi <= 2 * buffer.
  return static_cast<uint64_t>(
      std::floor(2.0 * error_buffer_ / samples_per_insert_));
}

}  // namespace xgdrl::replay
