// The replay table (Reverb's Table, specialised to DQN transitions): a ring
// of `capacity` items with FIFO eviction, a sampler (uniform or
// proportional-prioritised), a rate limiter, and reference-counted frames
// (each frame stored once; stacked states are rebuilt from frame handles on
// sampling).
//
// Items get stable keys 0, 1, 2, ... in insertion order; the item with key k
// lives in slot k % capacity while oldest_key() <= k < next_key(), so
// priority updates for evicted keys are recognised and ignored.
//
// Chunks are admitted per stream (actor_id, incarnation) in sequence order
// (go-back-N, see proto/wire.proto); a chunk is stored whole or not at all.
//
// Not thread-safe: one thread (the replay service loop) owns a Table. No call
// blocks; waiting for the rate limiter is the caller's business.
#ifndef XGDRL_REPLAY_TABLE_H_
#define XGDRL_REPLAY_TABLE_H_

#include <cstdint>
#include <memory>
#include <random>
#include <string>
#include <unordered_map>
#include <vector>

#include "common/state_spec.h"
#include "common/status.h"
#include "proto/config.pb.h"
#include "proto/wire.pb.h"
#include "replay/frame_store.h"
#include "replay/rate_limiter.h"
#include "replay/selectors.h"

namespace xgdrl::replay {

struct TableOptions {
  uint64_t capacity = 5000;  // transitions
  bool prioritized = false;
  double priority_exponent = 0.6;    // alpha
  double importance_exponent = 0.4;  // beta at the start
  // Beta goes linearly to importance_exponent_final over
  // importance_anneal_samples sampled items (0: constant).
  double importance_exponent_final = 0.4;
  uint64_t importance_anneal_samples = 0;
  uint64_t min_size_to_sample = 1;
  double samples_per_insert = 0;  // 0: no ratio
  double samples_per_insert_tolerance = 1;
  StateSpec state;  // frame stack and size of s and s', the action range
  bool compress_frames = true;
  int png_level = 6;
  uint32_t max_chunk_transitions = 1000;
  uint32_t max_batch_size = 4096;
  uint64_t seed = 0;  // sampler RNG seed

  // From a validated RunConfig (transport::ValidateReplayConfig).
  static TableOptions FromConfig(const proto::RunConfig& config);
};

// `body` with the checksum trailer a checkpoint ends with appended, so that
// tests and the fuzzer can hand RestoreCheckpoint any body, corrupt ones
// included, past its checksum.
std::string SealCheckpointBody(const std::string& body);

class Table {
 public:
  explicit Table(const TableOptions& options);
  Table(const Table&) = delete;
  Table& operator=(const Table&) = delete;

  // Distinct streams (actor_id, incarnation) a table tracks. A chunk of a
  // further stream makes the least recently seen one be forgotten (its
  // sequence state only; its items stay), so a flood of new streams cannot
  // lock real actors out: they are seen every few seconds.
  static constexpr size_t kMaxStreams = 4096;
  // Largest |Transition.reward| accepted. A CarRacing agent step earns at
  // most a few tiles (1000 / tiles each) and loses at most 100 (off the
  // playfield) plus 0.1 per frame; an n-step sum of up to 64 steps stays far
  // below this. Larger values can only be corrupt or hostile and would
  // poison the Q targets (a reward of 3e38 made the losses NaN in seconds).
  static constexpr double kMaxAbsReward = 1e4;
  // Largest Transition.bootstrap_steps accepted (learner.n_step limit).
  static constexpr uint32_t kMaxBootstrapSteps = 64;

  // Validates the chunk against the wire invariants and the options
  // (InvalidArgument, nothing stored), then applies the sequence and rate
  // limiter rules. The ack says STORED, DUPLICATE, OUT_OF_ORDER or
  // RETRY_LATER (retry_after_ms left 0 for the caller to fill). A stream the
  // table has no state for starts at the chunk's first_unacked_sequence
  // (the oldest the actor holds unacknowledged), or at its sequence when
  // the field is absent.
  StatusOr<proto::ChunkAck> InsertChunk(const proto::TransitionChunk& chunk);
  // The same without the rate limiter: a chunk stored before a crash and
  // read back from the chunk log (replay/chunk_log.h). Chunks the restored
  // checkpoint holds already come back DUPLICATE; a stream the table has no
  // state for starts at the chunk's own sequence (it was stored there).
  StatusOr<proto::ChunkAck> ReinsertLoggedChunk(
      const proto::TransitionChunk& chunk);

  // True if the rate limiter and min size allow `n` samples now.
  bool CanSample(uint32_t n) const;
  // Draws n items with replacement. InvalidArgument if n is 0 or above
  // max_batch_size; FailedPrecondition if !CanSample(n).
  StatusOr<proto::SampleBatch> Sample(uint32_t n);

  // Validates all priorities (finite, >= 0) first, then applies them;
  // evicted keys are counted as ignored.
  StatusOr<proto::PriorityUpdateAck> UpdatePriorities(
      const proto::PriorityUpdate& update);

  proto::ReplayStats Stats() const;
  uint64_t size() const { return next_key_ - oldest_key_; }
  uint64_t oldest_key() const { return oldest_key_; }
  uint64_t next_key() const { return next_key_; }
  size_t num_frames() const { return frames_.size(); }
  const TableOptions& options() const { return options_; }
  // The importance exponent beta for the next sample (annealed by the
  // number of items sampled so far, checkpoints included).
  double importance_exponent() const;
  // Bytes held per stored transition: frames (payload + bookkeeping) and
  // items, divided by size(). 0 when empty.
  double BytesPerTransition() const;

  // Writes every item, frame, stream state and counter to `path`
  // atomically (common/atomic_file.h). Format: a magic, delimited
  // proto/wire.proto records, and a trailer with the CRC-32 of all bytes
  // before it.
  Status SaveCheckpoint(const std::string& path) const;
  // Loads a checkpoint into this table. REQUIRES: the table is empty.
  // DataLoss, before anything is restored, when the checksum does not
  // match (a torn or corrupt file, or one without a trailer);
  // FailedPrecondition if state.frame_stack differs or the items do not fit;
  // DataLoss on an inconsistent file.
  Status RestoreCheckpoint(const std::string& path);

 private:
  struct Item {
    uint64_t key = 0;
    // frame_stack handles of s, then frame_stack handles of s'.
    std::vector<uint64_t> frames;
    uint32_t action = 0;
    float reward = 0;
    bool terminal = false;
    bool truncated = false;
    bool lap_finished = false;
    uint32_t actor_id = 0;
    uint32_t episode = 0;
    uint32_t step = 0;
    uint32_t bootstrap_steps = 1;
    float lap_left = -1;  // Transition.lap_left; < 0: absent
    float next_lap_left = -1;
    double priority = 0;  // raw
    uint32_t times_sampled = 0;
  };
  // The fields an Item shares with a Transition or a checkpoint's
  // ReplayCheckpointItem (read) and with a SampledItem or a
  // ReplayCheckpointItem (written): one copy each way (defined in table.cc).
  template <typename Message>
  static void ReadItemFields(const Message& m, Item* item);
  template <typename Message>
  static void WriteItemFields(const Item& item, Message* m);
  struct StreamState {
    uint64_t next_sequence = 0;
    uint64_t chunks = 0;
    uint64_t transitions = 0;
    uint64_t duplicates = 0;
    uint64_t last_seen = 0;  // stream_clock_ at its latest chunk
  };

  // Structure, ids, sizes and frame headers (cheap: every arrival).
  Status ValidateChunk(const proto::TransitionChunk& chunk) const;
  // Every PNG frame decodes (once the chunk is to be stored).
  Status DecodeChunkFrames(const proto::TransitionChunk& chunk) const;
  // from_log: ReinsertLoggedChunk (no rate limit; a new stream starts at
  // the chunk).
  StatusOr<proto::ChunkAck> Insert(const proto::TransitionChunk& chunk,
                                   bool from_log);
  void EvictOldest();
  // Stores one item at key next_key_ (evicting first when full). The item's
  // frame handles must already be referenced.
  void Append(Item item);

  TableOptions options_;
  // options_.state as the unsigned values of the wire's fields.
  const uint32_t frame_stack_, frame_size_, num_actions_;
  std::unique_ptr<Sampler> sampler_;
  RateLimiter rate_limiter_;
  FrameStore frames_;
  std::vector<Item> items_;  // slot = key % capacity
  uint64_t oldest_key_ = 0;
  uint64_t next_key_ = 0;
  double max_priority_ = 1.0;
  uint64_t evictions_ = 0;
  uint64_t priority_updates_ = 0;
  uint64_t ignored_priority_keys_ = 0;
  // Forgets the least recently seen stream (O(kMaxStreams), only when a new
  // stream arrives at a full map).
  void ForgetOldestStream();

  std::unordered_map<StreamKey, StreamState, StreamKeyHash> streams_;
  uint64_t stream_clock_ = 0;  // counts chunks, orders streams by recency
  uint64_t forgotten_streams_ = 0;
  std::mt19937_64 rng_;
};

}  // namespace xgdrl::replay

#endif  // XGDRL_REPLAY_TABLE_H_
