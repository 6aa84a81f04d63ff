#include "learner/stats_server.h"

#include <chrono>
#include <cmath>

#include "transport/envelope.h"

namespace xgdrl::learner {
namespace {

constexpr int64_t kMaxStatsMessageBytes = 1 << 16;

bool FiniteOrAbsent(bool has, double value) {
  return !has || std::isfinite(value);
}

}  // namespace

Status ValidateEpisodeStats(const proto::EpisodeStats& s) {
  if (!std::isfinite(s.episode_return())) {
    return InvalidArgumentError("EpisodeStats.episode_return is not finite");
  }
  if (s.length() < 1) {
    return InvalidArgumentError("EpisodeStats.length must be >= 1");
  }
  if (!(s.epsilon() >= 0 && s.epsilon() <= 1)) {
    return InvalidArgumentError("EpisodeStats.epsilon must be in [0, 1]");
  }
  if (s.tiles_visited() > s.tiles_total()) {
    return InvalidArgumentError("EpisodeStats.tiles_visited > tiles_total");
  }
  if (!FiniteOrAbsent(s.has_mean_q(), s.mean_q()) ||
      !FiniteOrAbsent(s.has_mean_p_learning(), s.mean_p_learning()) ||
      !FiniteOrAbsent(s.has_mean_p_introspection(), s.mean_p_introspection())) {
    return InvalidArgumentError("EpisodeStats mean values must be finite");
  }
  return Status::Ok();
}

StatusOr<std::unique_ptr<StatsServer>> StatsServer::Create(
    transport::Context* context, const std::string& endpoint, Handlers handlers,
    std::ostream* log) {
  transport::SocketOptions options;
  options.max_message_bytes = kMaxStatsMessageBytes;
  options.send_timeout_ms = 100;
  XG_ASSIGN_OR_RETURN(transport::Socket socket,
                      transport::Socket::Create(
                          context, transport::SocketKind::kRouter, options));
  XG_RETURN_IF_ERROR(socket.Bind(endpoint));
  XG_ASSIGN_OR_RETURN(std::string bound, socket.LastEndpoint());
  return std::unique_ptr<StatsServer>(new StatsServer(
      std::move(socket), std::move(bound), std::move(handlers), log));
}

void StatsServer::Reply(const std::string& identity,
                        const proto::Envelope& reply) {
  const Status sent =
      socket_.SendTo(identity, transport::EncodeEnvelope(reply));
  // A peer that vanished cannot be answered; nothing else to do.
  if (!sent.ok()) *log_ << "xgdrl-learner: stats reply: " << sent << std::endl;
}

proto::Envelope StatsServer::Dispatch(const proto::Envelope& request) {
  proto::Envelope reply;
  reply.set_request_id(request.request_id());
  proto::ControlAck* ack = reply.mutable_control_ack();
  switch (request.body_case()) {
    case proto::Envelope::kEpisodeStats: {
      const proto::EpisodeStats& stats = request.episode_stats();
      const Status valid = ValidateEpisodeStats(stats);
      if (!valid.ok()) {
        return transport::MakeErrorEnvelope(request.request_id(), valid);
      }
      uint64_t& next = next_episode_[{stats.actor_id(), stats.incarnation()}];
      if (stats.episode() < next) {
        ++duplicates_;
        ack->set_message("duplicate");
        return reply;
      }
      next = uint64_t{stats.episode()} + 1;
      if (handlers_.on_episode) handlers_.on_episode(stats);
      ack->set_message("counted");
      return reply;
    }
    case proto::Envelope::kResourceReport:
      if (handlers_.on_resources) {
        handlers_.on_resources(request.resource_report());
      }
      ack->set_message("recorded");
      return reply;
    case proto::Envelope::kControl: {
      if (!handlers_.on_control) break;
      StatusOr<std::string> done = handlers_.on_control(request.control());
      if (!done.ok()) {
        return transport::MakeErrorEnvelope(request.request_id(),
                                            done.status());
      }
      ack->set_message(*done);
      return reply;
    }
    default:
      break;
  }
  return transport::MakeErrorEnvelope(
      request.request_id(),
      InvalidArgumentError("the learner does not serve this message (body " +
                           std::to_string(request.body_case()) + ")"));
}

void StatsServer::HandleReadable() {
  while (true) {
    StatusOr<transport::RoutedMessage> message =
        socket_.ReceiveRouted(std::chrono::milliseconds(0));
    if (!message.ok()) {
      if (message.status().code() == StatusCode::kInvalidArgument) {
        ++rejected_;  // wrong frame count; no identity to answer reliably
        *log_ << "xgdrl-learner: rejected stats message: " << message.status()
              << std::endl;
        continue;
      }
      return;  // nothing queued (or the context is closing)
    }
    if (message->frames.size() != 1) {
      ++rejected_;
      *log_ << "xgdrl-learner: rejected stats message with "
            << message->frames.size() << " frames" << std::endl;
      Reply(message->identity,
            transport::MakeErrorEnvelope(
                0, InvalidArgumentError("expected one envelope frame")));
      continue;
    }
    const zmq::message_t& frame = message->frames[0];
    StatusOr<proto::Envelope> request = transport::DecodeEnvelope(
        frame.data(), frame.size(), kMaxStatsMessageBytes);
    if (!request.ok()) {
      ++rejected_;
      *log_ << "xgdrl-learner: rejected stats message: " << request.status()
            << std::endl;
      Reply(message->identity,
            transport::MakeErrorEnvelope(0, request.status()));
      continue;
    }
    proto::Envelope reply = Dispatch(*request);
    if (reply.has_error()) {
      ++rejected_;
      *log_ << "xgdrl-learner: rejected " << request->GetTypeName() << " body "
            << request->body_case() << ": " << reply.error().message()
            << std::endl;
    }
    Reply(message->identity, reply);
  }
}

}  // namespace xgdrl::learner
