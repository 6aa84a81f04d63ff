// ActorStatePublisher: an actor's latest state for the explainer, about
// every period_s (0.25 s by default), as a one-way proto::ActorState.
//
// The actor calls it each agent step; between publications that costs one
// steady-clock read:
//
//   if (publisher->Due()) {
//     ActorStateData data = ...;   // frames, snapshot, epsilon, ...
//     publisher->Publish(std::move(data));
//   }
//
// Publish() moves the data into the sender's bounded queue; the gray frames
// are PNG-encoded and the envelope built on the sender thread, so the
// actor's loop never waits for compression or for the explainer (which may
// be down: messages are then dropped and counted).
//
// Thread safety: one actor thread calls Due/Publish; the counters may be
// read from any thread.
#ifndef XGDRL_MONITORING_ACTOR_STATE_PUBLISHER_H_
#define XGDRL_MONITORING_ACTOR_STATE_PUBLISHER_H_

#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "common/state_spec.h"
#include "common/status.h"
#include "monitoring/report_sender.h"
#include "proto/config.pb.h"
#include "proto/explain.pb.h"

namespace xgdrl::monitoring {

// What the explainer needs to explain the actor's current state and to roll
// out from it (see proto::ActorState and proto::EpisodeSnapshot).
struct ActorStateData {
  // The state's gray frames, oldest first, each frame_size x frame_size.
  std::vector<std::vector<uint8_t>> frames;
  uint32_t frame_size = StateSpec{}.frame_size;
  // The episode's track: a reset seed, or a track file when non-empty.
  uint64_t track_seed = 0;
  std::string track_file;
  std::vector<uint32_t> actions;  // agent-step action indices since reset
  proto::EnvConfig env;           // protocol, frame_skip, max_frames, ...
  double epsilon = 0;
  uint32_t episode = 0;
  uint32_t step = 0;
  uint64_t weights_version = 0;
  double running_return = 0;   // shaped return so far
  int tiles_left_behind = -1;  // env::TilesLeftBehind; < 0: not known
  float lap_left = -1;         // env::LapLeftFraction; < 0: not known
};

struct ActorStatePublisherOptions {
  std::string endpoint;  // the explainer's ROUTER
  uint32_t actor_id = 0;
  uint64_t incarnation = 0;
  double period_s = 0.25;
  int png_level = 1;  // zlib effort 0..9
  std::optional<transport::CurveSettings> curve;  // as ReportSenderOptions
  // Time source for Due(); defaults to std::chrono::steady_clock (tests
  // inject a manual clock).
  std::function<std::chrono::steady_clock::time_point()> clock;
};

class ActorStatePublisher {
 public:
  static StatusOr<std::unique_ptr<ActorStatePublisher>> Create(
      const ActorStatePublisherOptions& options);

  // True if nothing was published yet or period_s has passed since the
  // last Publish().
  bool Due() const;

  // Hands the state to the sender thread (non-blocking). Returns false if
  // it was dropped because the queue was full.
  bool Publish(ActorStateData data);

  // Builds the message (PNG encoding included); InvalidArgument for frames
  // of the wrong size. Used by the sender thread; exposed for tests.
  static StatusOr<proto::ActorState> BuildState(
      const ActorStatePublisherOptions& options, const ActorStateData& data);

  uint64_t published() const { return published_; }
  uint64_t sent() const { return sender_->sent(); }
  uint64_t dropped() const { return sender_->dropped(); }

 private:
  using Clock = std::chrono::steady_clock;
  ActorStatePublisher(const ActorStatePublisherOptions& options,
                      std::unique_ptr<ReportSender> sender);

  ActorStatePublisherOptions options_;
  std::unique_ptr<ReportSender> sender_;
  bool has_published_ = false;
  Clock::time_point last_;
  uint64_t published_ = 0;
};

}  // namespace xgdrl::monitoring

#endif  // XGDRL_MONITORING_ACTOR_STATE_PUBLISHER_H_
