#include "explainer/explainer_service.h"

#include <algorithm>
#include <sstream>
#include <utility>
#include <vector>

#include "agent/agent_env.h"
#include "common/least_recent.h"
#include "env/car_racing_env.h"
#include "env/env_wrappers.h"
#include "explainer/episode_restore.h"
#include "explainer/ground_truth.h"
#include "explainer/state_input.h"
#include "monitoring/explain_wire.h"
#include "nn/io/proto_convert.h"
#include "nn/net_config.h"
#include "proto/nn.pb.h"
#include "transport/config_loader.h"
#include "transport/envelope.h"
#include "transport/wire_limits.h"

namespace xgdrl::explainer {
namespace {

using std::chrono::milliseconds;

double UnixSeconds() {
  return std::chrono::duration<double>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

std::optional<uint32_t> OptionalAction(const proto::ExplainRequest& r) {
  if (!r.has_action()) return std::nullopt;
  return r.action();
}

}  // namespace

StatusOr<ExplainerSettings> ResolveSettings(const proto::RunConfig& config) {
  const proto::ExplainerConfig& c = config.explainer();
  ExplainerSettings s;
  s.fixed_goal_reward = c.fixed_goal_reward();
  if (s.fixed_goal_reward < 0) {
    return InvalidArgumentError("explainer.fixed_goal_reward must be >= 0");
  }
  s.sigma = c.sigma();
  if (!(s.sigma >= 0 && s.sigma < 1)) {
    return InvalidArgumentError("explainer.sigma must be in [0, 1)");
  }
  if (c.normalization_window() > 0) {
    s.normalization_window = c.normalization_window();
  }
  if (c.max_rollouts_per_action() > 0) {
    s.max_rollouts_per_action = c.max_rollouts_per_action();
  }
  if (c.max_rollout_agent_steps() > 0) {
    s.max_rollout_agent_steps = c.max_rollout_agent_steps();
  }
  if (c.max_request_bytes() > 0) {
    if (c.max_request_bytes() > (64u << 20)) {
      return InvalidArgumentError("explainer.max_request_bytes above 64 MiB");
    }
    s.max_request_bytes = c.max_request_bytes();
  }
  s.max_actor_state_age_s = c.max_actor_state_age_s();
  XG_RETURN_IF_ERROR(transport::ValidateEnvConfig(config));
  s.state = transport::StateSpecOf(config);
  s.frame_skip = config.env().frame_skip();
  s.max_frames = config.env().max_frames();
  s.track_dir = config.explainer().track_dir();
  return s;
}

StatusOr<std::unique_ptr<ExplainerService>> ExplainerService::Create(
    const ExplainerOptions& options, transport::Context* context) {
  if (options.log == nullptr) return InvalidArgumentError("no log stream");
  if (options.endpoint.empty()) return InvalidArgumentError("no endpoint");
  XG_ASSIGN_OR_RETURN(ExplainerSettings settings,
                      ResolveSettings(options.config));
  std::unique_ptr<ExplainerService> service(
      new ExplainerService(options, settings));
  service->context_ = context;
  if (!options.calibration_path.empty()) {
    XG_ASSIGN_OR_RETURN(service->calibration_,
                        CalibrationSet::Load(options.calibration_path));
  }

  transport::SocketOptions router;
  router.max_message_bytes = int64_t(settings.max_request_bytes) * 16;
  router.send_timeout_ms = 100;
  router.send_hwm = 1000;
  router.recv_hwm = 1000;
  XG_ASSIGN_OR_RETURN(transport::Socket socket,
                      transport::Socket::Create(
                          context, transport::SocketKind::kRouter, router));
  XG_RETURN_IF_ERROR(socket.Bind(options.endpoint));
  XG_ASSIGN_OR_RETURN(service->endpoint_, socket.LastEndpoint());
  service->socket_.emplace(std::move(socket));

  if (!options.weights_endpoint.empty()) {
    transport::SocketOptions sub;
    sub.conflate = true;
    sub.max_message_bytes = transport::kMaxWeightsMessageBytes;
    XG_ASSIGN_OR_RETURN(
        transport::Socket weights,
        transport::Socket::Create(context, transport::SocketKind::kSub, sub));
    XG_RETURN_IF_ERROR(weights.Connect(options.weights_endpoint));
    service->weights_.emplace(std::move(weights));
  }

  std::ostringstream done;
  done << "inproc://xgdrl-explainer-done-" << service.get();
  service->done_endpoint_ = done.str();
  transport::SocketOptions pull;
  pull.max_message_bytes = -1;  // inproc from our own worker
  XG_ASSIGN_OR_RETURN(
      transport::Socket done_socket,
      transport::Socket::Create(context, transport::SocketKind::kPull, pull));
  XG_RETURN_IF_ERROR(done_socket.Bind(service->done_endpoint_));
  service->done_.emplace(std::move(done_socket));

  std::string csv;
  if (!options.run_dir.empty()) csv = options.run_dir + "/resources.csv";
  XG_ASSIGN_OR_RETURN(service->ledger_, ResourceLedger::Open(csv));

  ExplainerService* self = service.get();
  service->worker_ = std::thread([self] { self->WorkerLoop(); });
  return service;
}

ExplainerService::ExplainerService(const ExplainerOptions& options,
                                   const ExplainerSettings& settings)
    : options_(options),
      settings_(settings),
      policy_(settings.state),
      window_(settings.normalization_window) {}

ExplainerService::~ExplainerService() {
  {
    std::lock_guard<std::mutex> lock(jobs_mutex_);
    stop_ = true;
  }
  jobs_cv_.notify_all();
  if (worker_.joinable()) worker_.join();
}

Status ExplainerService::Run(const std::function<bool()>& should_stop) {
  while (!should_stop()) {
    Status s = ServeOnce(milliseconds(50));
    if (s.code() == StatusCode::kCancelled) return Status::Ok();
    XG_RETURN_IF_ERROR(s);
  }
  return Status::Ok();
}

Status ExplainerService::ServeOnce(milliseconds max_wait) {
  std::vector<transport::Socket*> sockets = {&*socket_, &*done_};
  if (weights_) sockets.push_back(&*weights_);
  std::vector<bool> ready;
  XG_RETURN_IF_ERROR(transport::PollReadable(sockets, max_wait, &ready));
  if (ready.size() > 2 && ready[2]) PollWeights();
  if (ready[1]) ForwardWorkerReplies();
  if (ready[0]) {
    // Drain what is queued, but bounded so weights and worker replies are
    // never starved by a flood of requests.
    for (int i = 0; i < 64; ++i) {
      StatusOr<transport::RoutedMessage> message =
          socket_->ReceiveRouted(milliseconds(0));
      if (message.status().code() == StatusCode::kDeadlineExceeded) break;
      if (message.status().code() == StatusCode::kInvalidArgument) {
        // Too many frames: nothing to answer to with certainty.
        *options_.log << "xgdrl-explainer: dropped a message: "
                      << message.status() << std::endl;
        ++errors_;
        continue;
      }
      XG_RETURN_IF_ERROR(message.status());
      HandleRequest(*message);
    }
  }
  return Status::Ok();
}

void ExplainerService::PollWeights() {
  for (;;) {
    StatusOr<std::vector<zmq::message_t>> frames =
        weights_->Receive(milliseconds(0));
    if (!frames.ok()) return;
    if (frames->size() != 1) continue;
    StatusOr<proto::Envelope> envelope = transport::DecodeEnvelope(
        (*frames)[0].data(), (*frames)[0].size(),
        static_cast<size_t>(transport::kMaxWeightsMessageBytes));
    Status s = envelope.status();
    if (s.ok() && envelope->body_case() != proto::Envelope::kWeights) {
      s = InvalidArgumentError("weights socket: not a WeightsUpdate");
    }
    if (s.ok()) s = InstallWeights(envelope->weights());
    if (!s.ok()) {
      *options_.log << "xgdrl-explainer: weights rejected: " << s << std::endl;
    }
  }
}

Status ExplainerService::InstallWeights(const proto::WeightsUpdate& update) {
  XG_ASSIGN_OR_RETURN(bool installed, policy_.Install(update));
  if (installed) {
    latest_weights_ = std::make_shared<const proto::WeightsUpdate>(update);
    *options_.log << "xgdrl-explainer: weights v" << update.version()
                  << " (learner step " << update.learner_step() << ", P "
                  << (policy_.has_p() ? "yes" : "no") << ")" << std::endl;
  }
  return Status::Ok();
}

void ExplainerService::ForwardWorkerReplies() {
  for (;;) {
    StatusOr<std::vector<zmq::message_t>> frames =
        done_->Receive(milliseconds(0));
    if (!frames.ok() || frames->size() != 2) return;
    const std::string identity = (*frames)[0].to_string();
    Status s = socket_->SendTo(identity, (*frames)[1].to_string());
    if (!s.ok()) {
      *options_.log << "xgdrl-explainer: reply lost: " << s << std::endl;
    }
  }
}

void ExplainerService::Reply(const std::string& identity,
                             const proto::ExplainEnvelope& reply) {
  Status s =
      socket_->SendTo(identity, monitoring::EncodeExplainEnvelope(reply));
  if (!s.ok()) {
    *options_.log << "xgdrl-explainer: reply lost: " << s << std::endl;
  }
}

void ExplainerService::Reject(const std::string& identity, uint64_t request_id,
                              const Status& status) {
  ++errors_;
  *options_.log << "xgdrl-explainer: rejected request " << request_id << ": "
                << status << std::endl;
  Reply(identity, monitoring::MakeExplainError(request_id, status));
}

void ExplainerService::HandleRequest(const transport::RoutedMessage& message) {
  if (message.frames.size() != 1) {
    Reject(message.identity, 0,
           InvalidArgumentError("expected one frame per message, got " +
                                std::to_string(message.frames.size())));
    return;
  }
  StatusOr<proto::ExplainEnvelope> request = monitoring::DecodeExplainEnvelope(
      message.frames[0].data(), message.frames[0].size(),
      settings_.max_request_bytes);
  if (!request.ok()) {
    Reject(message.identity, 0, request.status());
    return;
  }
  std::optional<proto::ExplainEnvelope> reply =
      Dispatch(message.identity, *request);
  if (reply.has_value()) {
    if (reply->body_case() == proto::ExplainEnvelope::kError) ++errors_;
    Reply(message.identity, *reply);
  }
}

StatusOr<const ExplainerService::LiveActor*> ExplainerService::FindActor(
    uint32_t actor_id) const {
  auto it = actors_.find(actor_id);
  if (it == actors_.end()) {
    std::string known;
    for (const auto& [id, live] : actors_) {
      known += (known.empty() ? "" : ", ") + std::to_string(id);
    }
    return NotFoundError("unknown actor " + std::to_string(actor_id) +
                         " (actors with a live state: " +
                         (known.empty() ? "none" : known) + ")");
  }
  if (settings_.max_actor_state_age_s > 0) {
    const double age =
        std::chrono::duration<double>(Clock::now() - it->second.received)
            .count();
    if (age > settings_.max_actor_state_age_s) {
      return FailedPreconditionError(
          "actor " + std::to_string(actor_id) + "'s latest state is " +
          std::to_string(age) + " s old; is the actor still running?");
    }
  }
  return &it->second;
}

StatusOr<GoalReward> ExplainerService::Goal(bool running_known,
                                            double running_return,
                                            const std::string& what) const {
  if (settings_.fixed_goal_reward > 0) {
    return GoalReward{settings_.fixed_goal_reward,
                      "success mode: the return of a finished lap "
                      "(explainer.fixed_goal_reward)"};
  }
  if (!running_known) {
    return InvalidArgumentError(
        "paper mode needs the episode's running return as R_T: send "
        "running_return with the frames (xgdrl-explain --running-return)");
  }
  return GoalReward{running_return,
                    "paper mode: the running return of " + what};
}

StatusOr<proto::Explanation> ExplainerService::Explain(
    proto::Question question, const std::optional<uint32_t>& action,
    const std::vector<float>& q, const std::vector<float>& p,
    const std::vector<float>& s, const GoalReward& goal, uint64_t version,
    std::optional<int> tiles_left_behind, std::optional<float> lap_left) {
  ExplainInputs inputs;
  inputs.tiles_left_behind = tiles_left_behind;
  inputs.lap_left = lap_left;
  inputs.question = question;
  if (action.has_value()) inputs.action = static_cast<int>(*action);
  inputs.q = q;
  inputs.p = p;
  inputs.s = s;
  inputs.calibration = &calibration_;
  inputs.goal = goal;
  inputs.sigma = settings_.sigma;
  inputs.weights_version = version;
  std::lock_guard<std::mutex> lock(window_mutex_);
  return BuildExplanation(inputs, &window_);
}

StatusOr<proto::Explanation> ExplainerService::ExplainInline(
    const proto::ExplainRequest& r) {
  std::vector<uint8_t> pixels;
  GoalReward goal;
  proto::StateInfo info;
  const proto::ActorState* actor_state = nullptr;
  std::optional<int> tiles_left_behind;  // known from live actors only
  std::optional<float> lap_left;         // likewise
  if (r.state().source_case() == proto::StateSource::kActorId) {
    XG_ASSIGN_OR_RETURN(const LiveActor* live, FindActor(r.state().actor_id()));
    actor_state = &live->state;
    XG_RETURN_IF_ERROR(DecodeFrames(actor_state->frames(),
                                    settings_.state.frame_stack,
                                    settings_.state.frame_size, &pixels));
    const std::string what = "actor " + std::to_string(r.state().actor_id()) +
                             "'s episode " +
                             std::to_string(actor_state->episode()) +
                             " at step " + std::to_string(actor_state->step());
    XG_ASSIGN_OR_RETURN(goal, Goal(true, actor_state->running_return(), what));
    info.set_source("actor " + std::to_string(r.state().actor_id()));
    info.set_actor_id(actor_state->actor_id());
    info.set_episode(actor_state->episode());
    info.set_step(actor_state->step());
    info.set_epsilon(actor_state->epsilon());
    info.set_actor_weights_version(actor_state->weights_version());
    if (actor_state->has_tiles_left_behind()) {
      tiles_left_behind = static_cast<int>(
          std::min<uint32_t>(actor_state->tiles_left_behind(), 1u << 20));
    }
    if (actor_state->has_lap_left() && actor_state->lap_left() >= 0.0f &&
        actor_state->lap_left() <= 1.0f) {
      lap_left = actor_state->lap_left();
    }
    info.set_state_age_s(
        std::chrono::duration<double>(Clock::now() - live->received).count());
  } else {
    const proto::FrameSet& set = r.state().frames();
    XG_RETURN_IF_ERROR(DecodeFrames(set.frames(), settings_.state.frame_stack,
                                    settings_.state.frame_size, &pixels));
    XG_ASSIGN_OR_RETURN(goal,
                        Goal(set.has_running_return(), set.running_return(),
                             "the client's "
                             "episode (sent with the frames)"));
    info.set_source("client frames");
  }
  if (!policy_.has_q()) {
    return FailedPreconditionError(
        "no weights yet: the explainer has not received a WeightsUpdate");
  }
  const std::vector<float> input = ToNetworkInput(pixels);
  const std::vector<float> q = policy_.Q(input.data());
  std::vector<float> p, success;
  if (policy_.has_p()) p = policy_.P(input.data());
  // The success network needs the time left, known for live actors only,
  // and the lap left when it takes it, known from actors that report it.
  if (policy_.has_s() && (actor_state != nullptr || !policy_.s_time_aware()) &&
      (lap_left.has_value() || !policy_.s_lap_aware())) {
    const proto::EnvConfig* episode_env =
        actor_state != nullptr && actor_state->snapshot().has_env()
            ? &actor_state->snapshot().env()
            : nullptr;
    success = policy_.S(
        input.data(),
        TimeLeft(actor_state != nullptr ? actor_state->step() : 0, episode_env),
        lap_left.value_or(0.0f));
  }
  XG_ASSIGN_OR_RETURN(
      proto::Explanation e,
      Explain(r.question(), OptionalAction(r), q, p, success, goal,
              policy_.version(), tiles_left_behind, lap_left));
  *e.mutable_state() = info;
  if (r.include_frames()) {
    if (actor_state != nullptr) {
      *e.mutable_frames() = actor_state->frames();
    } else {
      XG_RETURN_IF_ERROR(AppendPngFrames(pixels, settings_.state.frame_stack,
                                         settings_.state.frame_size,
                                         e.mutable_frames()));
    }
  }
  return e;
}

Status ExplainerService::Enqueue(Job job) {
  if (latest_weights_ == nullptr) {
    return FailedPreconditionError(
        "no weights yet: the explainer has not received a WeightsUpdate");
  }
  job.weights = latest_weights_;
  {
    std::lock_guard<std::mutex> lock(jobs_mutex_);
    if (jobs_.size() >= kMaxQueuedJobs) {
      return UnavailableError(
          "busy: " + std::to_string(jobs_.size()) +
          " episode replays / ground-truth runs queued; retry later");
    }
    jobs_.push_back(std::move(job));
  }
  jobs_cv_.notify_one();
  return Status::Ok();
}

std::optional<proto::ExplainEnvelope> ExplainerService::Dispatch(
    const std::string& identity, const proto::ExplainEnvelope& request) {
  const uint64_t id = request.request_id();
  auto error = [id](const Status& s) {
    return monitoring::MakeExplainError(id, s);
  };
  proto::ExplainEnvelope reply;
  reply.set_request_id(id);
  switch (request.body_case()) {
    case proto::ExplainEnvelope::kResourceReport: {
      ++reports_;
      Status s = ledger_->Record(request.resource_report(), UnixSeconds());
      if (!s.ok()) {
        *options_.log << "xgdrl-explainer: resource report dropped: " << s
                      << std::endl;
      }
      return std::nullopt;  // one-way
    }
    case proto::ExplainEnvelope::kActorState: {
      const proto::ActorState& state = request.actor_state();
      std::vector<uint8_t> pixels;
      Status s = DecodeFrames(state.frames(), settings_.state.frame_stack,
                              settings_.state.frame_size, &pixels);
      if (s.ok()) {
        ++actor_states_;
        if (actors_.size() >= kMaxLiveActors &&
            actors_.count(state.actor_id()) == 0) {
          // Forget the actor heard from least recently (5,000 fake ids
          // used to add 96 MB).
          EraseLeastRecent(&actors_,
                           [](const LiveActor& a) { return a.received; });
        }
        actors_[state.actor_id()] = LiveActor{state, Clock::now()};
      } else {
        ++errors_;
        *options_.log << "xgdrl-explainer: actor " << state.actor_id()
                      << " state dropped: " << s << std::endl;
      }
      return std::nullopt;  // one-way
    }
    case proto::ExplainEnvelope::kExplainRequest: {
      ++requests_;
      const proto::ExplainRequest& r = request.explain_request();
      switch (r.state().source_case()) {
        case proto::StateSource::kActorId:
        case proto::StateSource::kFrames: {
          StatusOr<proto::Explanation> e = ExplainInline(r);
          if (!e.ok()) return error(e.status());
          *reply.mutable_explanation() = std::move(e).value();
          return reply;
        }
        case proto::StateSource::kSnapshot: {
          Status s = Enqueue(Job{identity, id, request, nullptr, std::nullopt});
          if (!s.ok()) return error(s);
          return std::nullopt;
        }
        default:
          return error(InvalidArgumentError("request without a state source"));
      }
    }
    case proto::ExplainEnvelope::kGroundTruthRequest: {
      ++requests_;
      const proto::GroundTruthRequest& r = request.ground_truth_request();
      Job job{identity, id, request, nullptr, std::nullopt};
      if (r.state().source_case() == proto::StateSource::kActorId) {
        StatusOr<const LiveActor*> live = FindActor(r.state().actor_id());
        if (!live.ok()) return error(live.status());
        job.actor = (*live)->state;
      } else if (r.state().source_case() != proto::StateSource::kSnapshot) {
        return error(InvalidArgumentError(
            "ground truth needs an actor or an episode snapshot (frames "
            "alone cannot be rolled out)"));
      }
      if (r.rollouts_per_action() < 1 ||
          r.rollouts_per_action() > settings_.max_rollouts_per_action) {
        return error(
            OutOfRangeError("rollouts per action must be 1.." +
                            std::to_string(settings_.max_rollouts_per_action)));
      }
      Status s = Enqueue(std::move(job));
      if (!s.ok()) return error(s);
      return std::nullopt;
    }
    case proto::ExplainEnvelope::kResourcesRequest: {
      ++requests_;
      const proto::ResourcesRequest& r = request.resources_request();
      const size_t rows =
          r.max_history_rows() > 0 ? r.max_history_rows() : size_t{1000};
      *reply.mutable_resources() = ledger_->Reply(r.history(), rows);
      return reply;
    }
    case proto::ExplainEnvelope::kStatusRequest: {
      ++requests_;
      proto::ExplainerStatus* status = reply.mutable_status();
      status->set_weights_version(policy_.version());
      for (const auto& [actor_id, live] : actors_) status->add_actors(actor_id);
      status->set_requests(requests_);
      status->set_errors(errors_);
      status->set_resource_reports(reports_);
      status->set_actor_states(actor_states_);
      return reply;
    }
    default:
      return error(InvalidArgumentError(
          "not a request the explainer answers (body field " +
          std::to_string(request.body_case()) + ")"));
  }
}

void ExplainerService::WorkerLoop() {
  transport::SocketOptions push;
  push.max_message_bytes = -1;
  push.send_timeout_ms = 1000;
  StatusOr<transport::Socket> out =
      transport::Socket::Create(context_, transport::SocketKind::kPush, push);
  if (out.ok()) {
    Status s = out->Connect(done_endpoint_);
    if (!s.ok()) out = s;
  }
  for (;;) {
    Job job;
    {
      std::unique_lock<std::mutex> lock(jobs_mutex_);
      jobs_cv_.wait(lock, [this] { return stop_ || !jobs_.empty(); });
      if (stop_) return;
      job = std::move(jobs_.front());
      jobs_.pop_front();
    }
    proto::ExplainEnvelope reply =
        out.ok() ? RunJob(job)
                 : monitoring::MakeExplainError(job.request_id, out.status());
    if (!out.ok()) continue;  // no way back to the serving thread
    std::vector<zmq::message_t> frames;
    frames.emplace_back(job.identity.data(), job.identity.size());
    const std::string payload = monitoring::EncodeExplainEnvelope(reply);
    frames.emplace_back(payload.data(), payload.size());
    Status s = out->Send(std::move(frames));
    if (!s.ok()) {
      *options_.log << "xgdrl-explainer: worker reply lost: " << s << std::endl;
    }
  }
}

float ExplainerService::TimeLeft(uint32_t agent_step,
                                 const proto::EnvConfig* episode_env) const {
  uint32_t skip = settings_.frame_skip, frames = settings_.max_frames;
  if (episode_env != nullptr && episode_env->frame_skip() > 0 &&
      episode_env->max_frames() > 0) {
    skip = episode_env->frame_skip();
    frames = episode_env->max_frames();
  }
  return nn::TimeLeftFraction(agent_step, skip, frames);
}

proto::ExplainEnvelope ExplainerService::RunJob(const Job& job) {
  // Thread-local state of the worker: its env (GL context) and networks.
  static thread_local std::unique_ptr<env::CarRacingEnv> env;
  static thread_local std::unique_ptr<agent::LocalPolicy> policy;
  // Ground truth: the lockstep rollouts' extra envs (env is the first) and
  // a batch copy of the Q-network, parsed once per weights version.
  static thread_local std::vector<std::unique_ptr<env::CarRacingEnv>>
      rollout_envs;
  static thread_local std::unique_ptr<nn::Network> batch_q;
  static thread_local uint64_t batch_q_version = 0;
  const uint64_t id = job.request_id;
  auto fail = [id](const Status& s) {
    return monitoring::MakeExplainError(id, s);
  };
  if (env == nullptr) {
    StatusOr<std::unique_ptr<env::CarRacingEnv>> created =
        agent::CreateEnv(settings_.state);
    if (!created.ok()) return fail(created.status());
    env = std::move(created).value();
  }
  if (policy == nullptr) {
    policy = std::make_unique<agent::LocalPolicy>(settings_.state);
  }
  StatusOr<bool> installed = policy->Install(*job.weights);
  if (!installed.ok()) return fail(installed.status());

  const bool ground_truth =
      job.request.body_case() == proto::ExplainEnvelope::kGroundTruthRequest;
  const proto::StateSource& source =
      ground_truth ? job.request.ground_truth_request().state()
                   : job.request.explain_request().state();
  const proto::EpisodeSnapshot& snapshot =
      job.actor.has_value() ? job.actor->snapshot() : source.snapshot();
  const std::string what =
      job.actor.has_value()
          ? "actor " + std::to_string(job.actor->actor_id()) + "'s episode " +
                std::to_string(job.actor->episode())
          : std::string("the snapshot's episode");
  SnapshotLimits limits;
  limits.state = settings_.state;
  limits.track_dir = settings_.track_dir;
  StatusOr<RestoredEpisode> restored =
      RestoredEpisode::Restore(snapshot, limits, env.get());
  if (!restored.ok()) return fail(restored.status().WithContext("snapshot"));

  StatusOr<GoalReward> goal =
      Goal(true, restored->running_return(),
           what + " at step " + std::to_string(restored->agent_steps()));
  if (!goal.ok()) return fail(goal.status());
  const std::vector<float> input = ToNetworkInput(restored->pixels());
  const std::vector<float> q = policy->Q(input.data());
  std::vector<float> p, success;
  if (policy->has_p()) p = policy->P(input.data());
  const int tiles_left_behind = env::TilesLeftBehind(env->sim());
  const float lap_left = env::LapLeftFraction(env->sim());
  if (policy->has_s()) {
    success =
        policy->S(input.data(),
                  TimeLeft(static_cast<uint32_t>(restored->agent_steps()),
                           snapshot.has_env() ? &snapshot.env() : nullptr),
                  lap_left);
  }
  proto::StateInfo info;
  info.set_source(job.actor.has_value()
                      ? "actor " + std::to_string(job.actor->actor_id())
                      : "snapshot");
  info.set_step(static_cast<uint32_t>(restored->agent_steps()));
  if (job.actor.has_value()) {
    info.set_actor_id(job.actor->actor_id());
    info.set_episode(job.actor->episode());
    info.set_epsilon(job.actor->epsilon());
    info.set_actor_weights_version(job.actor->weights_version());
  }

  proto::ExplainEnvelope reply;
  reply.set_request_id(id);
  if (!ground_truth) {
    const proto::ExplainRequest& r = job.request.explain_request();
    StatusOr<proto::Explanation> e =
        Explain(r.question(), OptionalAction(r), q, p, success, *goal,
                policy->version(), tiles_left_behind, lap_left);
    if (!e.ok()) return fail(e.status());
    *e->mutable_state() = info;
    if (r.include_frames()) {
      Status s =
          AppendPngFrames(restored->pixels(), settings_.state.frame_stack,
                          settings_.state.frame_size, e->mutable_frames());
      if (!s.ok()) return fail(s);
    }
    *reply.mutable_explanation() = std::move(e).value();
    return reply;
  }

  const proto::GroundTruthRequest& r = job.request.ground_truth_request();
  GroundTruthOptions options;
  options.rollouts_per_action = static_cast<int>(r.rollouts_per_action());
  options.seed = r.seed();
  options.epsilon = r.has_epsilon()
                        ? r.epsilon()
                        : (job.actor.has_value() ? job.actor->epsilon() : 0.0);
  options.horizon_steps = static_cast<int>(r.horizon_steps());
  options.max_agent_steps = settings_.max_rollout_agent_steps;
  options.state = settings_.state;
  StatusOr<proto::Explanation> e =
      Explain(proto::WHY, std::nullopt, q, p, success, *goal, policy->version(),
              tiles_left_behind, lap_left);
  if (!e.ok()) return fail(e.status());
  *e->mutable_state() = info;
  const auto start = Clock::now();
  if (batch_q == nullptr || batch_q_version != policy->version()) {
    proto::NnWeights weights;
    if (!weights.ParseFromString(job.weights->network())) {
      return fail(DataLossError("WeightsUpdate.network: not an NnWeights"));
    }
    StatusOr<std::unique_ptr<nn::Network>> net = nn::NetworkFromProto(weights);
    if (!net.ok()) return fail(net.status().WithContext("Q-network"));
    batch_q = std::move(net).value();
    batch_q_version = policy->version();
  }
  // One env per concurrent rollout, each restored from the same snapshot
  // (a Box2D world cannot be copied).
  const size_t width =
      std::min<size_t>(settings_.rollout_envs, size_t{r.rollouts_per_action()} *
                                                   settings_.state.num_actions);
  std::vector<RestoredEpisode> extra;
  extra.reserve(width);
  std::vector<RestoredEpisode*> starts = {&*restored};
  for (size_t i = 1; i < width; ++i) {
    if (rollout_envs.size() < i) {
      StatusOr<std::unique_ptr<env::CarRacingEnv>> created =
          agent::CreateEnv(settings_.state);
      if (!created.ok()) return fail(created.status());
      rollout_envs.push_back(std::move(created).value());
    }
    StatusOr<RestoredEpisode> again =
        RestoredEpisode::Restore(snapshot, limits, rollout_envs[i - 1].get());
    if (!again.ok()) return fail(again.status().WithContext("snapshot"));
    extra.push_back(std::move(again).value());
    starts.push_back(&extra.back());
  }
  StatusOr<GroundTruthResult> result =
      RunGroundTruthLockstep(starts, batch_q.get(), options);
  if (!result.ok()) return fail(result.status());
  proto::GroundTruthReply* gt = reply.mutable_ground_truth();
  gt->set_weights_version(policy->version());
  gt->set_epsilon(options.epsilon);
  gt->set_seed(options.seed);
  gt->set_start_step(static_cast<uint32_t>(restored->agent_steps()));
  gt->set_agent_steps(result->agent_steps);
  gt->set_seconds(std::chrono::duration<double>(Clock::now() - start).count());
  for (const ActionOutcome& o : result->actions) {
    proto::ActionGroundTruth* a = gt->add_actions();
    a->set_action(o.action);
    a->set_rollouts(o.rollouts);
    a->set_lap_finished(o.lap_finished);
    a->set_p_monte_carlo(double(o.lap_finished) / o.rollouts);
    const WilsonInterval ci = Wilson(o.lap_finished, o.rollouts);
    a->set_wilson_low(ci.low);
    a->set_wilson_high(ci.high);
    a->set_mean_return(o.sum_return / o.rollouts);
    a->set_mean_steps(double(o.sum_steps) / o.rollouts);
    a->set_cut_by_horizon(o.cut_by_horizon);
    const proto::ActionExplanation& est = e->actions(o.action);
    a->set_p_learning(est.p_learning());
    a->set_p_introspection_rectified(est.p_introspection_rectified());
    a->set_p_introspection_normalized(est.p_introspection_normalized());
  }
  *gt->mutable_explanation() = std::move(e).value();
  gt->set_text(GroundTruthText(*gt, info.source()));
  return reply;
}

}  // namespace xgdrl::explainer
