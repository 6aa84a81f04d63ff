#include "explainer/explainer_service.h"

#include <sstream>
#include <utility>
#include <vector>

#include "explainer/state_input.h"
#include "monitoring/explain_wire.h"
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

}  // namespace

StatusOr<std::unique_ptr<ExplainerService>> ExplainerService::Create(
    const ExplainerOptions& options, transport::Context* context) {
  if (options.log == nullptr) return InvalidArgumentError("no log stream");
  if (options.endpoint.empty()) return InvalidArgumentError("no endpoint");
  XG_ASSIGN_OR_RETURN(ExplainerSettings settings,
                      ResolveSettings(options.config));
  CalibrationSet calibration;
  if (!options.calibration_path.empty()) {
    XG_ASSIGN_OR_RETURN(calibration,
                        CalibrationSet::Load(options.calibration_path));
  }
  std::unique_ptr<ExplainerService> service(new ExplainerService(
      options,
      std::make_unique<ExplainerCore>(settings, std::move(calibration))));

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
    XG_ASSIGN_OR_RETURN(transport::WeightsSubscriber weights,
                        transport::WeightsSubscriber::Connect(
                            context, options.weights_endpoint));
    service->weights_.emplace(std::move(weights));
  }

  std::string csv;
  if (!options.run_dir.empty()) csv = options.run_dir + "/resources.csv";
  XG_ASSIGN_OR_RETURN(service->ledger_, ResourceLedger::Open(csv));
  XG_ASSIGN_OR_RETURN(
      service->jobs_,
      EpisodeJobs::Start(service->core_.get(), context, &service->log_));
  return service;
}

ExplainerService::ExplainerService(const ExplainerOptions& options,
                                   std::unique_ptr<ExplainerCore> core)
    : options_(options),
      log_(options.log, "xgdrl-explainer: "),
      core_(std::move(core)),
      policy_(core_->settings().state),
      actors_(core_->settings().max_actor_state_age_s) {}

ExplainerService::~ExplainerService() = default;

Status ExplainerService::Run(const std::function<bool()>& should_stop) {
  while (!should_stop()) {
    Status s = ServeOnce(milliseconds(50));
    if (s.code() == StatusCode::kCancelled) return Status::Ok();
    XG_RETURN_IF_ERROR(s);
  }
  return Status::Ok();
}

Status ExplainerService::ServeOnce(milliseconds max_wait) {
  std::vector<transport::Socket*> sockets = {&*socket_, jobs_->answers()};
  if (weights_) sockets.push_back(weights_->socket());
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
        log_.Line() << "dropped a message: " << message.status();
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
    StatusOr<std::optional<proto::WeightsUpdate>> update = weights_->Poll();
    const bool bad_message =
        update.status().code() == StatusCode::kInvalidArgument;
    if (!bad_message && (!update.ok() || !update->has_value())) return;
    const Status s = bad_message ? update.status() : InstallWeights(**update);
    if (!s.ok()) log_.Line() << "weights rejected: " << s;
  }
}

Status ExplainerService::InstallWeights(const proto::WeightsUpdate& update) {
  XG_ASSIGN_OR_RETURN(bool installed, policy_.Install(update));
  if (installed) {
    latest_weights_ = std::make_shared<const proto::WeightsUpdate>(update);
    log_.Line() << "weights v" << update.version() << " (learner step "
                << update.learner_step() << ", P "
                << (policy_.has_p() ? "yes" : "no") << ", Q networks "
                << policy_.q_networks() << ")";
  }
  return Status::Ok();
}

void ExplainerService::ForwardWorkerReplies() {
  for (;;) {
    StatusOr<std::vector<zmq::message_t>> frames =
        jobs_->answers()->Receive(milliseconds(0));
    if (!frames.ok() || frames->size() != 2) return;
    const std::string identity = (*frames)[0].to_string();
    Status s = socket_->SendTo(identity, (*frames)[1].to_string());
    if (!s.ok()) {
      log_.Line() << "reply lost: " << s;
    }
  }
}

void ExplainerService::Reply(const std::string& identity,
                             const proto::ExplainEnvelope& reply) {
  Status s =
      socket_->SendTo(identity, monitoring::EncodeExplainEnvelope(reply));
  if (!s.ok()) {
    log_.Line() << "reply lost: " << s;
  }
}

void ExplainerService::Reject(const std::string& identity, uint64_t request_id,
                              const Status& status) {
  ++errors_;
  log_.Line() << "rejected request " << request_id << ": " << status;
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
      settings().max_request_bytes);
  if (!request.ok()) {
    Reject(message.identity, 0, request.status());
    return;
  }
  std::optional<proto::ExplainEnvelope> reply = Dispatch(
      message.identity, *request, transport::PeerAddress(message.frames[0]));
  if (reply.has_value()) {
    if (reply->body_case() == proto::ExplainEnvelope::kError) ++errors_;
    Reply(message.identity, *reply);
  }
}

Status ExplainerService::Enqueue(const std::string& identity, EpisodeJob job) {
  if (latest_weights_ == nullptr) {
    return FailedPreconditionError(
        "no weights yet: the explainer has not received a WeightsUpdate");
  }
  job.weights = latest_weights_;
  return jobs_->Enqueue(identity, std::move(job));
}

std::optional<proto::ExplainEnvelope> ExplainerService::Dispatch(
    const std::string& identity, const proto::ExplainEnvelope& request,
    const std::string& peer) {
  const uint64_t id = request.request_id();
  auto error = [id](const Status& s) {
    return monitoring::MakeExplainError(id, s);
  };
  proto::ExplainEnvelope reply;
  reply.set_request_id(id);
  switch (request.body_case()) {
    case proto::ExplainEnvelope::kResourceReport: {
      ++reports_;
      Status s =
          ledger_->Record(request.resource_report(), UnixSeconds(), peer);
      if (!s.ok()) {
        log_.Line() << "resource report dropped: " << s;
      }
      return std::nullopt;  // one-way
    }
    case proto::ExplainEnvelope::kActorState:
      RecordActorState(request.actor_state());
      return std::nullopt;  // one-way
    case proto::ExplainEnvelope::kExplainRequest: {
      ++requests_;
      const proto::ExplainRequest& r = request.explain_request();
      switch (r.state().source_case()) {
        case proto::StateSource::kActorId:
        case proto::StateSource::kFrames: {
          StatusOr<proto::Explanation> e =
              core_->ExplainInline(r, actors_, &policy_);
          if (!e.ok()) return error(e.status());
          *reply.mutable_explanation() = std::move(e).value();
          return reply;
        }
        case proto::StateSource::kSnapshot: {
          Status s = Enqueue(identity, {id, request, nullptr, std::nullopt});
          if (!s.ok()) return error(s);
          return std::nullopt;
        }
        default:
          return error(InvalidArgumentError("request without a state source"));
      }
    }
    case proto::ExplainEnvelope::kGroundTruthRequest: {
      ++requests_;
      StatusOr<EpisodeJob> job = core_->GroundTruthJob(request, actors_);
      if (!job.ok()) return error(job.status());
      Status s = Enqueue(identity, std::move(job).value());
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
      *reply.mutable_status() = CurrentStatus();
      return reply;
    }
    default:
      return error(InvalidArgumentError(
          "not a request the explainer answers (body field " +
          std::to_string(request.body_case()) + ")"));
  }
}

void ExplainerService::RecordActorState(const proto::ActorState& state) {
  // Decoded once here so a state that could never be explained is refused
  // when it arrives, not when a client asks about it.
  std::vector<uint8_t> pixels;
  Status s = DecodeFrames(state.frames(), settings().state.frame_stack,
                          settings().state.frame_size, &pixels);
  if (!s.ok()) {
    ++errors_;
    log_.Line() << "actor " << state.actor_id() << " state dropped: " << s;
    return;
  }
  ++actor_states_;
  actors_.Put(state, LiveActors::Clock::now());
}

proto::ExplainerStatus ExplainerService::CurrentStatus() const {
  proto::ExplainerStatus status;
  status.set_weights_version(policy_.version());
  for (uint32_t id : actors_.ids()) status.add_actors(id);
  status.set_requests(requests_);
  status.set_errors(errors_);
  status.set_resource_reports(reports_);
  status.set_actor_states(actor_states_);
  return status;
}

}  // namespace xgdrl::explainer
