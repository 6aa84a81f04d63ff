#include "learner/async_decoder.h"

#include <utility>

#include "common/check.h"

namespace xgdrl::learner {

// The decoder gets no thread pool: the learner's pool is busy with the
// networks while this thread decodes.
AsyncDecoder::AsyncDecoder(const StateSpec& spec, int cache_frames)
    : decoder_(spec, /*pool=*/nullptr, cache_frames),
      thread_([this] { Loop(); }) {}

AsyncDecoder::~AsyncDecoder() {
  {
    MutexLock lock(&mu_);
    stop_ = true;
  }
  cv_.SignalAll();
  thread_.join();
}

void AsyncDecoder::Start(proto::SampleBatch batch) {
  XG_CHECK(!in_flight_) << "AsyncDecoder::Start with a decode in flight";
  in_flight_ = true;
  {
    MutexLock lock(&mu_);
    batch_ = std::move(batch);
    out_ = &buffers_[next_buffer_];
    pending_ = true;
    done_ = false;
  }
  next_buffer_ ^= 1;
  cv_.SignalAll();
}

StatusOr<const DecodedBatch*> AsyncDecoder::Finish() {
  XG_CHECK(in_flight_) << "AsyncDecoder::Finish without a Start";
  in_flight_ = false;
  MutexLock lock(&mu_);
  while (!done_) cv_.Wait(&mu_);
  if (!status_.ok()) return status_;
  return static_cast<const DecodedBatch*>(out_);
}

uint64_t AsyncDecoder::cache_hits() const {
  MutexLock lock(&mu_);
  return hits_;
}

uint64_t AsyncDecoder::cache_misses() const {
  MutexLock lock(&mu_);
  return misses_;
}

void AsyncDecoder::Loop() {
  while (true) {
    proto::SampleBatch batch;
    DecodedBatch* out = nullptr;
    {
      MutexLock lock(&mu_);
      while (!pending_ && !stop_) cv_.Wait(&mu_);
      if (stop_ && !pending_) return;
      pending_ = false;
      batch.Swap(&batch_);
      out = out_;
    }
    // Outside the lock: Start and Finish do not touch the decoder or this
    // buffer until done_ is set.
    const Status status = decoder_.Decode(batch, out);
    {
      MutexLock lock(&mu_);
      status_ = status;
      hits_ = decoder_.cache_hits();
      misses_ = decoder_.cache_misses();
      done_ = true;
    }
    cv_.SignalAll();
  }
}

}  // namespace xgdrl::learner
