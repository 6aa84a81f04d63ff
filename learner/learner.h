// xgdrl-learner's training loop: sample from the replay, update Q and P
// (learner/update_core.h), send priorities, broadcast weights, count episodes
// for target copies, write metrics and checkpoints.
//
// Per update:
//   1. Await the SampleBatch requested last time and request the next one at
//      once (the replay samples while the learner trains). With
//      learner.p_own_batch the request is for 2 x batch_size items: the first
//      half trains Q, the second P (each frame still decoded once).
//   2. Hand it to the AsyncDecoder (learner/async_decoder.h), which decodes
//      it on its own thread (learner/batch_decoder.h: decoded frames are
//      cached by replay handle, at most 8192 frames of frame_size^2 bytes
//      plus their PNG bytes, ~70 MB), while UpdateCore::Step trains on the
//      batch decoded during the previous update. The sample for update
//      k + 2 is thus requested before update k's priorities are sent (as
//      with any asynchronous sampler).
//   3. Prioritised replay: PriorityUpdate{keys, |TD| + priority_epsilon} for
//      Q's items (not awaited; an ErrorReply is logged).
//   4. Targets: hard copy every target_update.every_steps updates, or every
//      every_episodes EpisodeStats counted (checked as reports arrive).
//   5. Weights: broadcast every weights_broadcast_period updates (version
//      +1); the newest broadcast is republished every 2 s.
// With learner.learning_rate_final, each update first sets Adam's rate from
// the budget's progress (learner/schedule.h); the progress line shows it.
// While waiting for the replay it serves the stats ROUTER, republishes and
// checkpoints. A replay that does not answer within sample_timeout_ms + 1 s
// is reconnected with exponential backoff (100 ms .. 5 s), logged; the
// learner never exits because of the replay. A rate-limited request
// (DEADLINE_EXCEEDED from the replay) is simply repeated.
//
// Checkpoints (learner/checkpoint.h) every checkpoint_period_s and every
// checkpoint_period_steps updates (either may be 0: off), on a
// CHECKPOINT control message, and when Run returns (SIGINT/SIGTERM,
// max_updates, SHUTDOWN control message). A resumed learner continues the
// step count, weights (bitwise), Adam state, counters and wall time; it then
// broadcasts version saved + 1. Versions published after the last
// checkpoint and before a crash are reused, so subscribers should switch on
// any version different from theirs.
//
// One thread of control (plus the nn ThreadPool's workers and the
// decoder's thread). The Context is borrowed.
#ifndef XGDRL_LEARNER_LEARNER_H_
#define XGDRL_LEARNER_LEARNER_H_

#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <ostream>
#include <string>
#include <vector>

#include "common/status.h"
#include "learner/async_decoder.h"
#include "learner/batch_decoder.h"
#include "learner/metrics.h"
#include "learner/replay_client.h"
#include "learner/stats_server.h"
#include "learner/update_core.h"
#include "learner/weights_publisher.h"
#include "nn/thread_pool.h"
#include "proto/config.pb.h"
#include "proto/nn.pb.h"

namespace xgdrl::learner {

struct LearnerOptions {
  // Outputs: episodes.csv, losses.csv, resources.csv; empty: none.
  std::string metrics_dir;
  // Empty: no checkpoints (and --resume is refused).
  std::string checkpoint_path;
  bool resume = false;
  std::ostream* log = nullptr;       // errors, retries (required)
  std::ostream* progress = nullptr;  // progress lines (may be null)
  double progress_period_s = 10;
  // The run's control token (transport::LoadControlToken): CHECKPOINT and
  // SHUTDOWN on the stats endpoint need it; empty: they are refused.
  std::string control_token;
  // Machine-readable status (common/status_file.h) for the supervisor,
  // rewritten at the start, with every progress line and at the end:
  // state (running|stopped), pid, weights, stats, step, updates_per_s,
  // episodes, env_frames, weights_version, replay_size. Empty: none.
  std::string status_file;
};

// Frames the learner's decoder caches for this config: the whole replay's
// when they fit in 8192, else 1,024 (learner.cc says why).
int DecoderCacheFrames(const proto::RunConfig& config);

class Learner {
 public:
  // Validates the config, builds the networks, loads the checkpoint on
  // resume, binds the weights PUB and stats ROUTER, connects to the replay.
  static StatusOr<std::unique_ptr<Learner>> Create(
      const proto::RunConfig& config, const LearnerOptions& options,
      transport::Context* context);

  // Trains until should_stop(), a SHUTDOWN message, learner.max_updates or
  // the budget (learner.max_env_frames, learner.max_wall_time_s);
  // then checkpoints and flushes. Errors: only local ones (files, sockets
  // that cannot be bound); the replay being away is not an error.
  Status Run(const std::function<bool()>& should_stop);

  uint64_t step() const { return step_; }
  uint64_t weights_version() const { return weights_version_; }
  uint64_t episodes() const { return episodes_; }
  uint64_t env_frames() const { return env_frames_; }
  uint64_t target_copies() const { return target_copies_; }
  const std::string& weights_endpoint() const { return publisher_->endpoint(); }
  const std::string& stats_endpoint() const { return stats_->endpoint(); }
  UpdateCore& core() { return *core_; }
  // Updates per second of wall time inside Run so far.
  double updates_per_second() const;

 private:
  using Clock = std::chrono::steady_clock;

  Learner(const proto::RunConfig& config, const LearnerOptions& options)
      : config_(config), options_(options) {}

  Status RequestSample(uint64_t* request_id);
  // Waits for the batch of *request_id, re-requesting as needed; returns
  // Cancelled on shutdown.
  StatusOr<proto::Envelope> ObtainBatch(uint64_t* request_id);
  // One update on a decoded batch (or a logged skip of a batch the decoder
  // refused).
  Status Update(const StatusOr<const DecodedBatch*>& decoded);
  void OnEpisode(const proto::EpisodeStats& stats);
  StatusOr<std::string> OnControl(const proto::Control& control);
  void OnIdle();
  Status Broadcast();
  Status Checkpoint();
  // Rewrites options_.status_file (if set); an I/O error is logged.
  void WriteStatus(const char* state, double updates_per_s);
  void CopyTargets();
  double WallTime() const;
  bool Stopping() const;
  // learner.max_env_frames or learner.max_wall_time_s reached.
  bool BudgetReached() const;

  proto::RunConfig config_;
  LearnerOptions options_;
  std::unique_ptr<nn::ThreadPool> pool_;
  std::unique_ptr<UpdateCore> core_;
  std::unique_ptr<AsyncDecoder> decoder_;
  std::unique_ptr<ReplayClient> replay_;
  std::unique_ptr<StatsServer> stats_;
  std::unique_ptr<WeightsPublisher> publisher_;
  MetricsWriter metrics_;
  bool metrics_open_ = false;

  uint64_t table_size_ = 0;  // the replay's size when the last batch was drawn
  std::vector<float> td_;
  bool prioritized_ = false;
  uint32_t request_items_ = 0;

  uint64_t step_ = 0;
  uint64_t weights_version_ = 0;
  // The Q ensemble of the checkpoint resumed from (proto
  // LearnerCheckpointHeader.q_ensemble_members), broadcast and checkpointed
  // until the first update; empty after it.
  std::vector<proto::NnWeights> q_ensemble_;
  uint64_t episodes_ = 0;
  uint64_t episodes_at_target_copy_ = 0;
  uint64_t step_at_target_copy_ = 0;
  uint64_t target_copies_ = 0;
  uint64_t samples_ = 0;
  uint64_t env_frames_ = 0;  // frames of the episodes counted
  double wall_offset_s_ = 0;
  uint64_t run_start_step_ = 0;
  uint64_t broadcast_step_ = 0;  // step_ at the last broadcast

  Clock::time_point start_;
  Clock::time_point last_republish_;
  Clock::time_point last_checkpoint_;
  uint64_t checkpoint_step_ = 0;  // step_ at the last checkpoint
  Clock::time_point last_flush_;
  Clock::time_point last_progress_;
  uint64_t progress_step_ = 0;
  uint64_t progress_hits_ = 0;    // decoder cache counters at the last
  uint64_t progress_misses_ = 0;  // progress line
  Clock::time_point last_wait_log_;
  bool shutdown_message_ = false;
  std::function<bool()> should_stop_;
};

}  // namespace xgdrl::learner

#endif  // XGDRL_LEARNER_LEARNER_H_
