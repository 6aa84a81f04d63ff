#include "replay/replay_service.h"

#include <algorithm>

#include "transport/control_auth.h"
#include "transport/envelope.h"

namespace xgdrl::replay {

using std::chrono::milliseconds;

StatusOr<std::unique_ptr<ReplayService>> ReplayService::Create(
    const proto::ReplayConfig& config, const std::string& endpoint,
    Table* table, transport::Context* context, std::ostream* log,
    const std::string& control_token) {
  transport::SocketOptions options;
  options.send_hwm = static_cast<int>(config.sndhwm());
  options.recv_hwm = static_cast<int>(config.rcvhwm());
  options.max_message_bytes = static_cast<int64_t>(config.max_message_bytes());
  options.router_mandatory = true;
  // Replies must not stall the loop behind one slow peer.
  options.send_timeout_ms = 100;
  XG_ASSIGN_OR_RETURN(transport::Socket socket,
                      transport::Socket::Create(
                          context, transport::SocketKind::kRouter, options));
  XG_RETURN_IF_ERROR(socket.Bind(endpoint));
  std::unique_ptr<ReplayService> service(
      new ReplayService(config, std::move(socket), table, log, control_token));
  XG_ASSIGN_OR_RETURN(service->endpoint_, service->socket_.LastEndpoint());
  return service;
}

ReplayService::ReplayService(const proto::ReplayConfig& config,
                             transport::Socket socket, Table* table,
                             std::ostream* log, std::string control_token)
    : config_(config),
      control_token_(std::move(control_token)),
      socket_(std::move(socket)),
      table_(table),
      log_(log) {}

Status ReplayService::Checkpoint(const std::string& path) {
  XG_RETURN_IF_ERROR(table_->SaveCheckpoint(path));
  last_checkpoint_ = Clock::now();
  if (chunk_log_ != nullptr && path == config_.checkpoint_path()) {
    XG_RETURN_IF_ERROR(chunk_log_->Truncate());
  }
  return Status::Ok();
}

void ReplayService::PeriodicWork() {
  const Clock::time_point now = Clock::now();
  if (chunk_log_ != nullptr && now - last_sync_ >= std::chrono::seconds(1)) {
    last_sync_ = now;
    const Status s = chunk_log_->Sync();
    if (!s.ok()) *log_ << "xgdrl-replay: chunk log: " << s << std::endl;
  }
  const uint32_t period = config_.checkpoint_period_s();
  if (period > 0 && !config_.checkpoint_path().empty() &&
      now - last_checkpoint_ >= std::chrono::seconds(period)) {
    const Status s = Checkpoint(config_.checkpoint_path());
    if (!s.ok())
      *log_ << "xgdrl-replay: periodic checkpoint: " << s << std::endl;
  }
}

Status ReplayService::Run(const std::function<bool()>& should_stop) {
  while (!should_stop() && !shutdown_requested_) {
    PeriodicWork();
    Status s = ServeOnce(milliseconds(50));
    // Cancelled means a signal interrupted the poll (SIGINT/SIGTERM); the
    // loop condition decides whether to stop.
    if (!s.ok() && s.code() != StatusCode::kCancelled) return s;
  }
  return Status::Ok();
}

Status ReplayService::Drain(milliseconds quiet, milliseconds limit) {
  const auto end = Clock::now() + limit;
  auto last = Clock::now();
  while (Clock::now() < end && Clock::now() - last < quiet) {
    const uint64_t before = received_;
    Status s = ServeOnce(std::min(quiet, milliseconds(20)));
    if (!s.ok() && s.code() != StatusCode::kCancelled) return s;
    if (received_ != before) last = Clock::now();
  }
  return Status::Ok();
}

Status ReplayService::ServeOnce(milliseconds max_wait) {
  milliseconds wait = max_wait;
  if (!pending_.empty()) {
    const auto now = Clock::now();
    for (const PendingSample& p : pending_) {
      wait = std::min(
          wait,
          std::max(milliseconds(0),
                   std::chrono::duration_cast<milliseconds>(p.deadline - now)));
    }
  }
  auto message = socket_.ReceiveRouted(wait);
  if (message.ok()) {
    Handle(*message);
    // Drain what else is queued without waiting, up to a bound so that held
    // samples are still looked at regularly.
    for (int i = 0; i < 256; ++i) {
      auto more = socket_.ReceiveRouted(milliseconds(0));
      if (!more.ok()) break;
      Handle(*more);
    }
  } else if (message.status().code() == StatusCode::kInvalidArgument) {
    ++rejected_;
    *log_ << "replay: rejected message: " << message.status() << std::endl;
  } else if (message.status().code() != StatusCode::kDeadlineExceeded) {
    return message.status();
  }
  ServePendingSamples();
  return Status::Ok();
}

void ReplayService::Handle(const transport::RoutedMessage& message) {
  ++received_;
  if (message.frames.size() != 1) {
    Reject(message.identity, 0,
           InvalidArgumentError("expected 1 payload frame, got " +
                                std::to_string(message.frames.size())));
    return;
  }
  auto request = transport::DecodeEnvelope(message.frames[0].data(),
                                           message.frames[0].size(),
                                           config_.max_message_bytes());
  if (!request.ok()) {
    Reject(message.identity, 0, request.status());
    return;
  }
  bool deferred = false;
  proto::Envelope reply = Dispatch(message.identity, *request, &deferred);
  if (deferred) return;
  reply.set_request_id(request->request_id());
  if (reply.has_error()) {
    ++rejected_;
    *log_ << "replay: rejected request " << request->request_id() << ": "
          << reply.error().code() << ": " << reply.error().message()
          << std::endl;
  }
  Reply(message.identity, std::move(reply));
}

proto::Envelope ReplayService::Dispatch(const std::string& identity,
                                        const proto::Envelope& request,
                                        bool* deferred) {
  proto::Envelope reply;
  switch (request.body_case()) {
    case proto::Envelope::kTransitionChunk: {
      auto ack = table_->InsertChunk(request.transition_chunk());
      if (!ack.ok()) return transport::MakeErrorEnvelope(0, ack.status());
      if (chunk_log_ != nullptr && ack->result() == proto::ChunkAck::STORED) {
        // Logged before the ack leaves. A failed write cannot unstore the
        // chunk; it is counted and logged, and the ack still goes out.
        const Status logged = chunk_log_->Append(request.transition_chunk());
        if (!logged.ok()) {
          ++chunk_log_errors_;
          *log_ << "xgdrl-replay: chunk log: " << logged << std::endl;
        }
      }
      if (ack->result() == proto::ChunkAck::RETRY_LATER) {
        ack->set_retry_after_ms(config_.retry_after_ms());
        ++retry_later_;
      }
      *reply.mutable_chunk_ack() = *ack;
      // Inserts may unblock held samples.
      ServePendingSamples();
      return reply;
    }
    case proto::Envelope::kSampleRequest: {
      const proto::SampleRequest& r = request.sample_request();
      if (r.batch_size() == 0 || r.batch_size() > config_.max_batch_size()) {
        return transport::MakeErrorEnvelope(
            0, InvalidArgumentError(
                   "batch size " + std::to_string(r.batch_size()) +
                   " outside 1.." + std::to_string(config_.max_batch_size())));
      }
      if (pending_.empty() && table_->CanSample(r.batch_size())) {
        auto batch = table_->Sample(r.batch_size());
        if (!batch.ok()) return transport::MakeErrorEnvelope(0, batch.status());
        *reply.mutable_sample_batch() = std::move(batch).value();
        return reply;
      }
      if (pending_.size() >= config_.max_pending_sample_requests()) {
        return transport::MakeErrorEnvelope(
            0, UnavailableError("too many held sample requests"));
      }
      pending_.push_back({identity, request.request_id(), r.batch_size(),
                          Clock::now() + milliseconds(r.timeout_ms())});
      *deferred = true;
      return reply;
    }
    case proto::Envelope::kPriorityUpdate: {
      auto ack = table_->UpdatePriorities(request.priority_update());
      if (!ack.ok()) return transport::MakeErrorEnvelope(0, ack.status());
      *reply.mutable_priority_update_ack() = *ack;
      return reply;
    }
    case proto::Envelope::kControl: {
      const proto::Control& c = request.control();
      if (Status auth = transport::AuthorizeControl(c, control_token_);
          !auth.ok()) {
        ++rejected_;
        *log_ << "xgdrl-replay: refused control command " << c.command()
              << " from a peer: " << auth << std::endl;
        return transport::MakeErrorEnvelope(0, auth);
      }
      switch (c.command()) {
        case proto::Control::STATS: {
          proto::ReplayStats stats = table_->Stats();
          stats.set_rejected_messages(rejected_);
          stats.set_chunk_log_errors(chunk_log_errors_);
          stats.set_retry_later_replies(retry_later_);
          stats.set_pending_sample_requests(pending_.size());
          *reply.mutable_replay_stats() = std::move(stats);
          return reply;
        }
        case proto::Control::CHECKPOINT: {
          const std::string path =
              c.path().empty() ? config_.checkpoint_path() : c.path();
          if (path.empty()) {
            return transport::MakeErrorEnvelope(
                0, FailedPreconditionError("no checkpoint path configured"));
          }
          Status s = Checkpoint(path);
          if (!s.ok()) return transport::MakeErrorEnvelope(0, s);
          reply.mutable_control_ack()->set_message("checkpoint written to " +
                                                   path);
          return reply;
        }
        case proto::Control::SHUTDOWN:
          shutdown_requested_ = true;
          reply.mutable_control_ack()->set_message("shutting down");
          return reply;
        default:
          return transport::MakeErrorEnvelope(
              0, InvalidArgumentError("unknown control command " +
                                      std::to_string(c.command())));
      }
    }
    case proto::Envelope::kEpisodeStats:
    case proto::Envelope::kResourceReport:
      reply.mutable_control_ack()->set_message("noted");
      return reply;
    default:
      return transport::MakeErrorEnvelope(
          0, InvalidArgumentError("the replay does not accept body " +
                                  std::to_string(request.body_case())));
  }
}

void ReplayService::ServePendingSamples() {
  const auto now = Clock::now();
  // Oldest first, so a big request is not starved by small ones.
  while (!pending_.empty()) {
    PendingSample& p = pending_.front();
    if (table_->CanSample(p.batch_size)) {
      proto::Envelope reply;
      auto batch = table_->Sample(p.batch_size);
      reply = batch.ok() ? proto::Envelope()
                         : transport::MakeErrorEnvelope(0, batch.status());
      if (batch.ok()) *reply.mutable_sample_batch() = std::move(batch).value();
      reply.set_request_id(p.request_id);
      Reply(p.identity, std::move(reply));
      pending_.pop_front();
    } else if (p.deadline <= now) {
      Reply(p.identity,
            transport::MakeErrorEnvelope(
                p.request_id,
                DeadlineExceededError("the rate limiter held sampling (size " +
                                      std::to_string(table_->size()) + ")")));
      pending_.pop_front();
    } else {
      break;
    }
  }
  // Expire held requests behind the head too.
  for (auto it = pending_.begin(); it != pending_.end();) {
    if (it->deadline <= now) {
      Reply(it->identity,
            transport::MakeErrorEnvelope(
                it->request_id,
                DeadlineExceededError("the rate limiter held sampling")));
      it = pending_.erase(it);
    } else {
      ++it;
    }
  }
}

void ReplayService::Reject(const std::string& identity, uint64_t request_id,
                           const Status& status) {
  ++rejected_;
  *log_ << "replay: rejected message: " << status << std::endl;
  Reply(identity, transport::MakeErrorEnvelope(request_id, status));
}

void ReplayService::Reply(const std::string& identity, proto::Envelope reply) {
  Status s =
      socket_.SendTo(identity, transport::EncodeEnvelope(std::move(reply)));
  if (!s.ok()) *log_ << "replay: reply dropped: " << s << std::endl;
}

}  // namespace xgdrl::replay
