// SampleBatch (proto/wire.proto) -> float state stacks for the networks.
//
// Each distinct frame of the batch is decoded once (PNG or raw gray8) and
// scaled to [0, 1] (x / 255, as the paper's preprocessing), then the stacks
// s and s' of every item are assembled from those frames, oldest first, in
// nn::Network's layout (n x frame_stack x size x size floats). Buffers are
// reused across calls, so the steady state does not allocate.
//
// Everything the replay controls is validated before use: item count, stack
// lengths, frame indices, frame shapes, actions < num_actions, finite
// rewards and importance weights >= 0. A violation is InvalidArgument and
// leaves the output unspecified.
//
// Thread safety: not thread-safe. The optional ThreadPool (borrowed) splits
// the frame decoding; it must not be used concurrently by someone else.
#ifndef XGDRL_LEARNER_BATCH_DECODER_H_
#define XGDRL_LEARNER_BATCH_DECODER_H_

#include <cstdint>
#include <vector>

#include "common/status.h"
#include "learner/targets.h"
#include "nn/thread_pool.h"
#include "nn/types.h"
#include "proto/wire.pb.h"

namespace xgdrl::learner {

struct DecodedBatch {
  BatchScalars scalars;
  nn::AlignedVector<float> states;       // n x stack x size x size
  nn::AlignedVector<float> next_states;  // same layout
  uint64_t table_size = 0;               // replay size when sampled
  int distinct_frames = 0;               // frames decoded for this batch
};

class BatchDecoder {
 public:
  BatchDecoder(uint32_t frame_stack, uint32_t frame_size, int num_actions,
               nn::ThreadPool* pool = nullptr);

  Status Decode(const proto::SampleBatch& batch, DecodedBatch* out);

  int64_t state_floats() const { return state_floats_; }

 private:
  Status DecodeFrames(const proto::SampleBatch& batch);
  Status CheckItem(const proto::SampledItem& item, int num_frames) const;

  uint32_t stack_;
  uint32_t size_;
  int num_actions_;
  nn::ThreadPool* pool_;
  int64_t frame_floats_;                       // size * size
  int64_t state_floats_;                       // stack * size * size
  nn::AlignedVector<float> frames_;            // distinct frames, scaled
  std::vector<std::vector<uint8_t>> scratch_;  // per decode thread
  std::vector<Status> thread_status_;
};

}  // namespace xgdrl::learner

#endif  // XGDRL_LEARNER_BATCH_DECODER_H_
