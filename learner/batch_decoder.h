// SampleBatch (proto/wire.proto) -> float state stacks for the networks.
//
// Frames are decoded once and kept: SampleBatch.frames[i].frame_id is the
// replay's stable handle of a stored frame, so the decoder caches decoded
// pixels by handle (FIFO eviction, `cache_frames` entries of
// frame_size^2 bytes plus the encoded bytes). A cached entry is used only if
// the encoded bytes are identical to the ones it was decoded from, so a
// restarted replay that reuses handles for other frames cannot produce wrong
// pixels. With uniform sampling each stored frame is sampled hundreds of
// times, so in steady state only the newly inserted frames are inflated.
// The stacks s and s' of every item are assembled, oldest first, in
// nn::Network's layout (n x frame_stack x size x size) as 8-bit pixels: the
// networks scale them to [0, 1] (x / 255, as the paper's preprocessing)
// while they read them (Network::ForwardBytes), so no float copy of the
// batch is made. Buffers are reused across calls.
//
// Everything the replay controls is validated before use: item count, stack
// lengths, frame indices, frame shapes, actions < num_actions, finite
// rewards and importance weights >= 0. A violation is InvalidArgument and
// leaves the output unspecified (the cache stays consistent).
//
// Thread safety: not thread-safe. The optional ThreadPool (borrowed) splits
// the decoding of cache misses; it must not be used concurrently.
#ifndef XGDRL_LEARNER_BATCH_DECODER_H_
#define XGDRL_LEARNER_BATCH_DECODER_H_

#include <cstdint>
#include <string>
#include <unordered_map>
#include <vector>

#include "common/state_spec.h"
#include "common/status.h"
#include "learner/targets.h"
#include "nn/thread_pool.h"
#include "nn/types.h"
#include "proto/wire.pb.h"

namespace xgdrl::learner {

struct DecodedBatch {
  BatchScalars scalars;
  // n x stack x size x size pixels, for nn::Network::ForwardBytes (each
  // stands for pixel / 255).
  std::vector<uint8_t> states;
  std::vector<uint8_t> next_states;  // same layout
  uint64_t table_size = 0;           // replay size when sampled
  int distinct_frames = 0;           // frames decoded for this batch
};

class BatchDecoder {
 public:
  // cache_frames: decoded frames kept (grown to twice a batch's frames if
  // a batch needs more).
  // Batches of states of `spec` (ValidateStateSpec ok).
  explicit BatchDecoder(const StateSpec& spec, nn::ThreadPool* pool = nullptr,
                        int cache_frames = 8192);

  Status Decode(const proto::SampleBatch& batch, DecodedBatch* out);

  int64_t state_pixels() const { return state_pixels_; }
  // Frames served from the cache / inflated, since construction.
  uint64_t cache_hits() const { return hits_; }
  uint64_t cache_misses() const { return misses_; }

 private:
  struct Slot {
    uint64_t handle = 0;
    bool valid = false;
    uint64_t stamp = 0;  // generation of the last batch that used it
    proto::FrameEncoding encoding = proto::FRAME_ENCODING_UNSPECIFIED;
    std::string encoded;
    std::vector<uint8_t> pixels;
  };
  Status DecodeFrames(const proto::SampleBatch& batch);
  Status CheckItem(const proto::SampledItem& item, int num_frames) const;
  int TakeVictim();

  uint32_t stack_;
  uint32_t size_;
  int num_actions_;
  nn::ThreadPool* pool_;
  int64_t frame_pixels_;  // size * size
  int64_t state_pixels_;  // stack * size * size
  std::vector<Slot> slots_;
  std::unordered_map<uint64_t, int> index_;  // handle -> slot
  int next_victim_ = 0;
  uint64_t generation_ = 0;
  std::vector<int> frame_slot_;        // batch frame index -> slot
  std::vector<int> misses_list_;       // batch frame indices to inflate
  std::vector<Status> thread_status_;  // per decode thread
  uint64_t hits_ = 0;
  uint64_t misses_ = 0;
};

}  // namespace xgdrl::learner

#endif  // XGDRL_LEARNER_BATCH_DECODER_H_
