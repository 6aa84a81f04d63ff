// Actor: one xgdrl-actor process's work. It steps CarRacing (AgentEnv:
// frame skip + the configured protocol), picks actions epsilon-greedily with
// its local Q copy, streams transitions to the replay (ExperienceStream),
// switches to new weights from the learner's PUB between agent steps
// (LocalPolicy) and sends one EpisodeStats per finished episode to the
// learner's stats ROUTER.
//
// Seeds (common/seed.h; no clock): the action RNG is derived from (run
// seed, actor id, incarnation) and the track of episode e from (run seed,
// actor id, incarnation, e), so a restarted actor (new incarnation) does not
// repeat its predecessor's tracks, and a rerun with the same ids is the same.
//
// Sockets (all addresses from config.endpoints):
//   replay         DEALER, go-back-N chunks (see experience_stream.h)
//   weights        SUB with ZMQ_CONFLATE: only the newest WeightsUpdate
//   learner_stats  DEALER; EpisodeStats are best effort: one that cannot be
//                  queued (learner unreachable and the queue full) is
//                  reported on the log, never retried. ControlAck replies are
//                  drained and not otherwise used.
// All reconnect on their own after a peer restart (ZeroMQ); the stream
// resends what the replay did not acknowledge.
//
// Log lines (one per line on `log`, prefixed "xgdrl-actor[<id>]: "):
//   "episode E return R length L frames F tiles T/N lap 0|1 epsilon X
//    weights V"   one per finished episode (scripts and tests parse it)
//   "weights V (learner step S)"   each switch to new weights
//   "stopped: ..."   the final accounting (see Run)
//
// Not thread-safe: Run on one thread; the Context is borrowed.
#ifndef XGDRL_ACTOR_ACTOR_H_
#define XGDRL_ACTOR_ACTOR_H_

#include <cstdint>
#include <deque>
#include <functional>
#include <memory>
#include <ostream>
#include <random>
#include <string>
#include <vector>

#include "actor/epsilon.h"
#include "actor/experience_stream.h"
#include "actor/n_step.h"
#include "agent/agent_env.h"
#include "agent/policy.h"
#include "common/counter_file.h"
#include "common/status.h"
#include "env/car_racing_env.h"
#include "monitoring/actor_state_publisher.h"
#include "monitoring/resource_reporter.h"
#include "proto/config.pb.h"
#include "proto/wire.pb.h"
#include "transport/socket.h"
#include "transport/weights_subscriber.h"

namespace xgdrl::actor {

struct ActorOptions {
  uint32_t actor_id = 0;
  // A new value per restart of the same actor id (the supervisor's restart
  // count); starts a fresh replay stream.
  uint64_t incarnation = 0;
  std::ostream* log = nullptr;  // not owned; required
  // Where to keep the accounting counters (accounting/actor_counters.h);
  // empty: none.
  std::string counters_path;
};

struct ActorSummary {
  uint64_t episodes = 0;
  uint64_t agent_steps = 0;
  uint64_t env_frames = 0;
  uint64_t weights_installed = 0;  // switches to a new version
  uint64_t weights_rejected = 0;   // updates that failed to parse/check
  uint64_t stats_dropped = 0;      // EpisodeStats that could not be queued
  uint64_t weights_version = 0;    // current
  double last_return = 0;
};

class Actor {
 public:
  // Validates the env and actor sections, creates the env (renderer) and
  // connects the sockets. InvalidArgument for a config the actor cannot run
  // (e.g. env.frame_size other than the renderer's 96).
  static StatusOr<std::unique_ptr<Actor>> Create(const proto::RunConfig& config,
                                                 const ActorOptions& options,
                                                 transport::Context* context);

  // First, with actor.first_weights_wait_ms > 0, waits that long for the
  // learner's first weights (DeadlineExceeded if none arrive; OK at once on
  // should_stop). Then runs episodes until actor.max_episodes (0: no limit)
  // or should_stop()
  // (checked between agent steps, also while waiting for acks). Then seals
  // what is buffered, waits up to 2 x ack_timeout (at most 5 s) for the
  // replay's acks and logs "stopped: ..." with the unacknowledged rest
  // (ExperienceStream::DescribeUnacked). An episode cut by should_stop is
  // not reported. Errors: env failures, a replay ErrorReply, socket errors.
  Status Run(const std::function<bool()>& should_stop);

  const ActorSummary& summary() const { return summary_; }
  const ExperienceStream& stream() const { return *stream_; }

 private:
  Actor(const proto::RunConfig& config, const ActorOptions& options,
        transport::Socket replay, transport::WeightsSubscriber weights,
        transport::Socket stats);
  // Returns false if should_stop cut the episode.
  StatusOr<bool> RunEpisode(const std::function<bool()>& should_stop);
  // Waits (pumping the stream) until the stream has room; false on stop.
  StatusOr<bool> WaitForRoom(const std::function<bool()>& should_stop);
  void PollWeights();
  // actor.first_weights_wait_ms: false if should_stop() came first.
  StatusOr<bool> AwaitFirstWeights(const std::function<bool()>& should_stop);
  void DrainStatsReplies();
  void SendEpisodeStats(const proto::EpisodeStats& stats);
  StatusOr<uint64_t> AddNewestFrame();
  // Hands the current state to the explainer when its period is due.
  void PublishState(uint64_t track_seed, uint32_t episode);
  std::ostream& Log();
  // Copies the stream's and the summary's counts into counters_ (if any).
  void PublishCounters();

  proto::RunConfig config_;
  ActorOptions options_;
  transport::Socket replay_;
  transport::WeightsSubscriber weights_;
  transport::Socket stats_;
  std::unique_ptr<env::CarRacingEnv> env_;
  std::unique_ptr<agent::AgentEnv> agent_env_;
  std::unique_ptr<ExperienceStream> stream_;
  agent::LocalPolicy policy_;
  EpsilonSchedule epsilon_;
  NStepAccumulator n_step_;               // learner.n_step returns
  std::vector<proto::Transition> ready_;  // emitted by n_step_ this step
  std::mt19937_64 rng_;
  ActorSummary summary_;
  uint64_t next_stats_request_id_ = 1;
  std::vector<uint8_t> stack_pixels_;  // frame_stack frames, oldest first
  std::vector<float> state_;           // network input of the current state
  // Explainer feeds (null when endpoints.explainer is empty).
  std::unique_ptr<monitoring::ResourceReporter> reporter_;
  std::unique_ptr<monitoring::ActorStatePublisher> state_publisher_;
  std::vector<uint32_t> episode_actions_;  // agent actions since reset
  std::unique_ptr<CounterFile> counters_;  // null without counters_path
};

}  // namespace xgdrl::actor

#endif  // XGDRL_ACTOR_ACTOR_H_
