// The explainer service (xgdrl-explainer): the socket adapter over the
// explainer's domain. It answers "why / why not" and ground-truth queries
// about the agent's decisions, keeps the live actors' latest states and the
// cluster's resource ledger (proto/explain.proto has the protocol,
// explainer_core.h the answers, episode_worker.h the episode replays).
//
// Sockets: a ROUTER bound to options.endpoint (clients, reporters, actor
// state publishers), a SUB (ZMQ_CONFLATE) connected to the learner's
// weights PUB, and the worker's inproc PULL of finished replies
// (episode_jobs.h).
//
// Threads: the serving thread (Run/ServeOnce) answers everything cheap
// inline: explanations of live-actor and client-frame states (two batch-1
// forward passes), resources, status; it records reports and actor states
// and installs new weights. Requests that replay an episode (snapshot
// states, all ground truth) go to one worker thread (EpisodeJobs: an
// EpisodeWorker with its own env and network copies) through a bounded
// queue (kMaxQueuedJobs; beyond it the reply is UNAVAILABLE "busy"), so a long
// Monte-Carlo run never delays other clients' answers. Destruction cancels
// a running ground truth (the rollouts stop within one agent step; an
// episode replay in progress, at most max_frames steps, runs to its end). Both
// threads log through one LogSink: whole lines, never interleaved.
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

#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <ostream>
#include <string>

#include "agent/policy.h"
#include "common/log_sink.h"
#include "common/status.h"
#include "explainer/episode_jobs.h"
#include "explainer/explainer_core.h"
#include "explainer/resource_ledger.h"
#include "proto/config.pb.h"
#include "proto/explain.pb.h"
#include "proto/wire.pb.h"
#include "transport/socket.h"
#include "transport/weights_subscriber.h"

namespace xgdrl::explainer {

struct ExplainerOptions {
  // A valid env section (transport::ValidateEnvConfig) gives the state
  // shape; explainer.* the limits and introspection settings (0 fields take
  // the defaults documented in proto/config.proto).
  proto::RunConfig config;
  std::string endpoint;          // ROUTER to bind, e.g. tcp://127.0.0.1:5553
  std::string weights_endpoint;  // learner PUB to subscribe; empty: none
  std::string run_dir;           // resources.csv goes here; empty: no file
  // Calibration maps (xgdrl-eval --fit-calibration); empty: raw values only.
  std::string calibration_path;
  std::ostream* log = nullptr;  // one line per rejected message; required
};

class ExplainerService {
 public:
  static StatusOr<std::unique_ptr<ExplainerService>> Create(
      const ExplainerOptions& options, transport::Context* context);
  // Cancels the worker's job, if any, and joins it.
  ~ExplainerService();

  // The bound endpoint with its resolved port.
  const std::string& endpoint() const { return endpoint_; }
  const ExplainerSettings& settings() const { return core_->settings(); }

  // Serves until should_stop() (checked at least every 50 ms).
  Status Run(const std::function<bool()>& should_stop);
  // Waits at most max_wait for input and handles everything that arrived.
  Status ServeOnce(std::chrono::milliseconds max_wait);

  // Installs weights as a broadcast would (e.g. files given at start).
  // Errors leave the current weights.
  Status InstallWeights(const proto::WeightsUpdate& update);
  uint64_t weights_version() const { return policy_.version(); }

  static constexpr size_t kMaxQueuedJobs = EpisodeJobs::kMaxQueuedJobs;
  static constexpr size_t kMaxLiveActors = LiveActors::kMaxLiveActors;

 private:
  ExplainerService(const ExplainerOptions& options,
                   std::unique_ptr<ExplainerCore> core);
  void HandleRequest(const transport::RoutedMessage& message);
  // The reply to a request, or nullopt when the worker will answer (or the
  // message is one-way). `peer`: the sender's address (transport::PeerAddress).
  std::optional<proto::ExplainEnvelope> Dispatch(
      const std::string& identity, const proto::ExplainEnvelope& request,
      const std::string& peer);
  void RecordActorState(const proto::ActorState& state);
  proto::ExplainerStatus CurrentStatus() const;
  // Hands an episode job to the worker with the newest weights.
  Status Enqueue(const std::string& identity, EpisodeJob job);
  void PollWeights();
  void ForwardWorkerReplies();
  void Reply(const std::string& identity, const proto::ExplainEnvelope& reply);
  void Reject(const std::string& identity, uint64_t request_id,
              const Status& status);

  ExplainerOptions options_;
  LogSink log_;
  std::unique_ptr<ExplainerCore> core_;
  std::string endpoint_;
  std::optional<transport::Socket> socket_;
  std::optional<transport::WeightsSubscriber> weights_;
  // The serving thread's copy of the networks, and the update they came
  // from (shared with queued jobs).
  agent::LocalPolicy policy_;
  std::shared_ptr<const proto::WeightsUpdate> latest_weights_;
  LiveActors actors_;
  std::unique_ptr<ResourceLedger> ledger_;
  uint64_t requests_ = 0;
  uint64_t errors_ = 0;
  uint64_t reports_ = 0;
  uint64_t actor_states_ = 0;

  // Last member: destroyed (cancelled, joined) first.
  std::unique_ptr<EpisodeJobs> jobs_;
};

}  // namespace xgdrl::explainer

#endif  // XGDRL_EXPLAINER_EXPLAINER_SERVICE_H_
