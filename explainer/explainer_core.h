// The explainer's domain, without sockets: its resolved settings, the live
// actors' latest states, and ExplainerCore, which turns a state and the
// policy's networks into an Explanation (proto/explain.proto). The socket
// adapter (explainer_service.h) and the episode worker (episode_worker.h)
// both answer through one ExplainerCore.
#ifndef XGDRL_EXPLAINER_EXPLAINER_CORE_H_
#define XGDRL_EXPLAINER_EXPLAINER_CORE_H_

#include <chrono>
#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "agent/policy.h"
#include "common/mutex.h"
#include "common/state_spec.h"
#include "common/status.h"
#include "env/action.h"
#include "explainer/calibration.h"
#include "explainer/explanation.h"
#include "explainer/introspection.h"
#include "proto/config.pb.h"
#include "proto/explain.pb.h"
#include "proto/wire.pb.h"

namespace xgdrl::explainer {

// The resolved explainer settings (defaults applied, validated).
struct ExplainerSettings {
  double fixed_goal_reward = 0;  // > 0: success mode
  double sigma = 0;
  size_t normalization_window = 256;
  uint32_t max_rollouts_per_action = 256;
  // 300000 covers K = 64 from any state of a 1000-frame, frame-skip-3
  // episode (worst case 64 x 12 x 334 = 256512 agent steps); measured
  // ~1.2k agent steps/s on the loaded 2-core dev box (xgdrl-ground-truth-
  // bench): ~50 s when PAPER early ends cut rollouts (~57k steps from 50
  // steps in), up to ~3.5 min if every rollout runs to max_frames.
  uint64_t max_rollout_agent_steps = 300000;
  // Ground truth: envs stepped in lockstep (one rollout each, one batched
  // Q-network Forward per agent step); each extra env adds ~0.9 MiB resident
  // with the cpu state canvas (19 MiB with OSMesa's; xgdrl-ground-truth-
  // bench prints it). Measured on the 2-core box: 4 envs no faster
  // than 1 (46 vs 48 s for K = 64; physics and rendering dominate), so 1,
  // the plain sequential rollouts; raise it where batched inference pays.
  size_t rollout_envs = 1;
  // Threads stepping the rollouts (explainer.ground_truth_threads; 0
  // resolves to one per core), each with rollout_envs envs and its own
  // Q-network copy (its env as above; the paper net's copy well under
  // 1 MiB).
  size_t ground_truth_threads = 1;
  size_t max_request_bytes = 1 << 20;
  double max_actor_state_age_s = 0;
  StateSpec state;
  env::DiscreteActionSet actions;  // the env section's (the actions' names)
  // The time-aware success network's input: env frames per agent step and
  // per episode.
  uint32_t frame_skip = 3;
  uint32_t max_frames = 1000;
  std::string track_dir;  // snapshot track files by name (empty: refused)
};
// From the env and explainer sections. InvalidArgument for out-of-range
// values (an env section ValidateEnvConfig refuses, sigma outside [0, 1),
// ...).
StatusOr<ExplainerSettings> ResolveSettings(const proto::RunConfig& config);

// The latest state of each live actor, at most kMaxLiveActors of them (the
// least recently heard from is forgotten: 5,000 fake ids used to add 96 MB).
// Not thread-safe (the serving thread's).
class LiveActors {
 public:
  using Clock = std::chrono::steady_clock;
  struct Entry {
    proto::ActorState state;
    Clock::time_point received;
  };
  static constexpr size_t kMaxLiveActors = 256;

  // max_age_s > 0: Find refuses states older than that.
  explicit LiveActors(double max_age_s) : max_age_s_(max_age_s) {}

  void Put(proto::ActorState state, Clock::time_point received);
  // NotFound (naming the actors known) or FailedPrecondition (too old).
  StatusOr<const Entry*> Find(uint32_t actor_id) const;
  std::vector<uint32_t> ids() const;

 private:
  double max_age_s_;
  std::map<uint32_t, Entry> actors_;
};

// A request the episode worker answers (episode_worker.h).
struct EpisodeJob {
  uint64_t request_id = 0;
  // An ExplainRequest with a snapshot state, or a GroundTruthRequest.
  proto::ExplainEnvelope request;
  std::shared_ptr<const proto::WeightsUpdate> weights;  // required
  // Ground truth of a live actor's state: its latest state, whose snapshot
  // is replayed.
  std::optional<proto::ActorState> actor;
};

// What is known of a state besides its frames.
struct StateFacts {
  // The agent step of the state in its episode, when known (live actors
  // and snapshots; client frames have none), and the episode's env section
  // when it differs from the configured one (null: the configured).
  std::optional<uint32_t> agent_step;
  const proto::EnvConfig* episode_env = nullptr;
  std::optional<int> tiles_left_behind;  // env::TilesLeftBehind
  std::optional<float> lap_left;         // env::LapLeftFraction, in [0, 1]
};

// Thread-safe: the normalisation window is guarded by a mutex; everything
// else is read-only after construction.
class ExplainerCore {
 public:
  ExplainerCore(const ExplainerSettings& settings, CalibrationSet calibration);

  const ExplainerSettings& settings() const { return settings_; }

  // R_T: the configured lap return in success mode, else the running
  // return (InvalidArgument when it is not known). `what` names the
  // episode in the goal's source.
  StatusOr<GoalReward> Goal(bool running_known, double running_return,
                            const std::string& what) const;

  // Evaluates the policy's networks on `pixels` (settings().state) and
  // builds the answer to `question` about `action` (nullopt: the greedy
  // one). The success network is asked only when its side inputs are known
  // (the time left needs facts.agent_step, the lap left facts.lap_left).
  // FailedPrecondition before the policy has a Q-network.
  StatusOr<proto::Explanation> ExplainState(agent::LocalPolicy* policy,
                                            const std::vector<uint8_t>& pixels,
                                            const StateFacts& facts,
                                            proto::Question question,
                                            std::optional<uint32_t> action,
                                            const GoalReward& goal);

  // The episode worker's job for a GroundTruthRequest envelope: with the
  // actor's latest state when it names a live actor. NotFound (unknown
  // actor), InvalidArgument (no actor or snapshot), OutOfRange (rollouts
  // per action outside 1..max_rollouts_per_action). The job's weights are
  // left for the caller.
  StatusOr<EpisodeJob> GroundTruthJob(const proto::ExplainEnvelope& request,
                                      const LiveActors& actors) const;

  // An ExplainRequest about a live actor's latest state or the client's
  // frames (answered on the serving thread: two batch-1 forward passes).
  StatusOr<proto::Explanation> ExplainInline(const proto::ExplainRequest& r,
                                             const LiveActors& actors,
                                             agent::LocalPolicy* policy);

 private:
  // The time-aware success network's side input at `agent_step`.
  float TimeLeft(uint32_t agent_step,
                 const proto::EnvConfig* episode_env) const;

  const ExplainerSettings settings_;
  const CalibrationSet calibration_;
  Mutex window_mutex_;
  RollingMinMax window_ XG_GUARDED_BY(window_mutex_);
};

// What an explanation says of a live actor's state (source, ids, step,
// epsilon, weights version).
proto::StateInfo ActorStateInfo(const proto::ActorState& state);

// The request's action, if it names one.
std::optional<uint32_t> OptionalAction(const proto::ExplainRequest& r);

}  // namespace xgdrl::explainer

#endif  // XGDRL_EXPLAINER_EXPLAINER_CORE_H_
