// The explainer service (xgdrl-explainer): answers "why / why not" and
// ground-truth queries about the agent's decisions, keeps the live actors'
// latest states and the cluster's resource ledger (proto/explain.proto has
// the protocol, explainer/explanation.h the answers).
//
// Sockets: a ROUTER bound to options.endpoint (clients, reporters, actor
// state publishers), a SUB (ZMQ_CONFLATE) connected to the learner's
// weights PUB, and an inproc PULL for the worker's finished replies.
//
// Threads: the serving thread (Run/ServeOnce) answers everything cheap
// inline: explanations of live-actor and client-frame states (two batch-1
// forward passes), resources, status; it records reports and actor states
// and installs new weights. Requests that replay an episode (snapshot
// states, all ground truth) go to one worker thread with its own env and
// network copies through a bounded queue (kMaxQueuedJobs; beyond it the
// reply is UNAVAILABLE "busy"), so a long Monte-Carlo run never delays
// other clients' answers.
//
// Errors: every malformed, oversized (> explainer.max_request_bytes),
// wrong-version, multi-frame or unanswerable request (no weights yet,
// unknown actor, unknown action, bad frames) gets an ErrorReply and the
// loop keeps serving; one-way messages that are bad are logged and dropped.
// Messages beyond 16 x max_request_bytes are cut by ZMQ_MAXMSGSIZE (the
// peer is disconnected before anything is allocated).
//
// The Context is borrowed and must outlive the service. Run/ServeOnce and
// InstallWeights on one thread.
#ifndef XGDRL_EXPLAINER_EXPLAINER_SERVICE_H_
#define XGDRL_EXPLAINER_EXPLAINER_SERVICE_H_

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <ostream>
#include <string>
#include <thread>

#include "agent/policy.h"
#include "common/state_spec.h"
#include "common/status.h"
#include "env/car_racing_env.h"
#include "explainer/calibration.h"
#include "explainer/explanation.h"
#include "explainer/introspection.h"
#include "explainer/resource_ledger.h"
#include "proto/config.pb.h"
#include "proto/explain.pb.h"
#include "proto/wire.pb.h"
#include "transport/socket.h"

namespace xgdrl::explainer {

struct ExplainerOptions {
  // env.frame_stack / frame_size / num_actions give the state shape;
  // explainer.* the limits and introspection settings (0 fields take the
  // defaults documented in proto/config.proto).
  proto::RunConfig config;
  std::string endpoint;          // ROUTER to bind, e.g. tcp://127.0.0.1:5553
  std::string weights_endpoint;  // learner PUB to subscribe; empty: none
  std::string run_dir;           // resources.csv goes here; empty: no file
  // Calibration maps (xgdrl-eval --fit-calibration); empty: raw values only.
  std::string calibration_path;
  std::ostream* log = nullptr;  // one line per rejected message; required
};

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
  // Q-network Forward per agent step); each extra env adds ~16 MiB resident
  // (its OSMesa renderer). Measured on the 2-core box: 4 envs no faster
  // than 1 (46 vs 48 s for K = 64; physics and rendering dominate), so 1,
  // the plain sequential rollouts; raise it where batched inference pays.
  size_t rollout_envs = 1;
  size_t max_request_bytes = 1 << 20;
  double max_actor_state_age_s = 0;
  StateSpec state;
  // The time-aware success network's input: env frames per agent step and
  // per episode.
  uint32_t frame_skip = 3;
  uint32_t max_frames = 1000;
  std::string track_dir;  // snapshot track files by name (empty: refused)
};
// InvalidArgument for out-of-range values (sigma outside [0, 1), ...).
StatusOr<ExplainerSettings> ResolveSettings(const proto::RunConfig& config);

class ExplainerService {
 public:
  static StatusOr<std::unique_ptr<ExplainerService>> Create(
      const ExplainerOptions& options, transport::Context* context);
  ~ExplainerService();

  // The bound endpoint with its resolved port.
  const std::string& endpoint() const { return endpoint_; }
  const ExplainerSettings& settings() const { return settings_; }

  // Serves until should_stop() (checked at least every 50 ms).
  Status Run(const std::function<bool()>& should_stop);
  // Waits at most max_wait for input and handles everything that arrived.
  Status ServeOnce(std::chrono::milliseconds max_wait);

  // Installs weights as a broadcast would (e.g. files given at start).
  // Errors leave the current weights.
  Status InstallWeights(const proto::WeightsUpdate& update);
  uint64_t weights_version() const { return policy_.version(); }

  static constexpr size_t kMaxQueuedJobs = 4;
  // Live actor states kept (the least recently heard from is forgotten).
  static constexpr size_t kMaxLiveActors = 256;

 private:
  using Clock = std::chrono::steady_clock;
  struct LiveActor {
    proto::ActorState state;
    Clock::time_point received;
  };
  struct Job {
    std::string identity;
    uint64_t request_id = 0;
    proto::ExplainEnvelope request;
    std::shared_ptr<const proto::WeightsUpdate> weights;
    std::optional<proto::ActorState> actor;  // actor-sourced ground truth
  };

  ExplainerService(const ExplainerOptions& options,
                   const ExplainerSettings& settings);
  void HandleRequest(const transport::RoutedMessage& message);
  // The reply to a request, or nullopt when a worker will answer.
  std::optional<proto::ExplainEnvelope> Dispatch(
      const std::string& identity, const proto::ExplainEnvelope& request);
  StatusOr<proto::Explanation> ExplainInline(const proto::ExplainRequest& r);
  Status Enqueue(Job job);
  void PollWeights();
  void ForwardWorkerReplies();
  void Reply(const std::string& identity, const proto::ExplainEnvelope& reply);
  void Reject(const std::string& identity, uint64_t request_id,
              const Status& status);
  StatusOr<const LiveActor*> FindActor(uint32_t actor_id) const;
  StatusOr<GoalReward> Goal(bool running_known, double running_return,
                            const std::string& what) const;
  // Thread-safe (window mutex): shared by the serving and worker threads.
  // The env of the worker: the configured frame stack.
  // The success network's side input at an agent step of an episode whose
  // env section is episode_env (null: the configured env).
  float TimeLeft(uint32_t agent_step,
                 const proto::EnvConfig* episode_env) const;
  StatusOr<proto::Explanation> Explain(
      proto::Question question, const std::optional<uint32_t>& action,
      const std::vector<float>& q, const std::vector<float>& p,
      const std::vector<float>& s, const GoalReward& goal, uint64_t version,
      std::optional<int> tiles_left_behind, std::optional<float> lap_left);

  void WorkerLoop();
  proto::ExplainEnvelope RunJob(const Job& job);

  ExplainerOptions options_;
  ExplainerSettings settings_;
  std::string endpoint_;
  std::optional<transport::Socket> socket_;
  std::optional<transport::Socket> weights_;
  std::optional<transport::Socket> done_;  // PULL from the worker
  std::string done_endpoint_;
  transport::Context* context_ = nullptr;
  agent::LocalPolicy policy_;
  std::shared_ptr<const proto::WeightsUpdate> latest_weights_;
  std::map<uint32_t, LiveActor> actors_;
  std::unique_ptr<ResourceLedger> ledger_;
  uint64_t requests_ = 0;
  uint64_t errors_ = 0;
  uint64_t reports_ = 0;
  uint64_t actor_states_ = 0;

  std::mutex window_mutex_;
  RollingMinMax window_;        // guarded by window_mutex_
  CalibrationSet calibration_;  // set in Create, read-only afterwards

  std::mutex jobs_mutex_;
  std::condition_variable jobs_cv_;
  std::deque<Job> jobs_;  // guarded by jobs_mutex_
  bool stop_ = false;     // guarded by jobs_mutex_
  std::thread worker_;
};

}  // namespace xgdrl::explainer

#endif  // XGDRL_EXPLAINER_EXPLAINER_SERVICE_H_
