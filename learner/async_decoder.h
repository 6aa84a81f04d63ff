// Decodes the next sample batch on its own thread while the learner trains on
// the one before: the batch's PNG frames and float stacks (BatchDecoder) cost
// a fifth of an update, and the networks leave part of a core idle.
//
// One decode is in flight at a time. Start(batch) hands a batch to the
// thread; Finish() waits for it and returns the decoded batch, which stays
// valid until the second Start after it (two buffers alternate), so the
// caller can train on it while the next batch decodes. The decoder owns its
// BatchDecoder (and so its frame cache); the results are those of a
// BatchDecoder fed the same batches in the same order.
//
// Thread safety: Start and Finish must be called from one thread, in turn
// (Start, Finish, Start, Finish, ...). The destructor waits for a decode in
// flight and joins the thread.
#ifndef XGDRL_LEARNER_ASYNC_DECODER_H_
#define XGDRL_LEARNER_ASYNC_DECODER_H_

#include <memory>
#include <thread>

#include "common/mutex.h"
#include "common/state_spec.h"
#include "common/status.h"
#include "common/thread_annotations.h"
#include "learner/batch_decoder.h"
#include "proto/wire.pb.h"

namespace xgdrl::learner {

class AsyncDecoder {
 public:
  AsyncDecoder(const StateSpec& spec, int cache_frames);
  ~AsyncDecoder();
  AsyncDecoder(const AsyncDecoder&) = delete;
  AsyncDecoder& operator=(const AsyncDecoder&) = delete;

  // Starts decoding `batch`. REQUIRES: no decode in flight (every Start is
  // followed by a Finish before the next Start).
  void Start(proto::SampleBatch batch);
  // Waits for the decode Start began. On success the batch (valid until the
  // second Start after this call); else BatchDecoder::Decode's error.
  // REQUIRES: a Start before it.
  StatusOr<const DecodedBatch*> Finish();

  // The decoder's cache counters (BatchDecoder::cache_hits/misses) after
  // the last decode that ended; may be called at any time.
  uint64_t cache_hits() const;
  uint64_t cache_misses() const;

 private:
  void Loop();

  BatchDecoder decoder_;  // used by the thread only while a decode is out
  DecodedBatch buffers_[2];
  int next_buffer_ = 0;  // the buffer the next Start decodes into

  mutable Mutex mu_;
  CondVar cv_;
  bool pending_ XG_GUARDED_BY(mu_) = false;  // a batch waits for the thread
  bool done_ XG_GUARDED_BY(mu_) = false;     // the thread finished it
  bool stop_ XG_GUARDED_BY(mu_) = false;
  bool in_flight_ = false;  // Start called, Finish not yet (caller's thread)
  proto::SampleBatch batch_ XG_GUARDED_BY(mu_);
  DecodedBatch* out_ XG_GUARDED_BY(mu_) = nullptr;
  Status status_ XG_GUARDED_BY(mu_);
  uint64_t hits_ XG_GUARDED_BY(mu_) = 0;
  uint64_t misses_ XG_GUARDED_BY(mu_) = 0;
  std::thread thread_;
};

}  // namespace xgdrl::learner

#endif  // XGDRL_LEARNER_ASYNC_DECODER_H_
