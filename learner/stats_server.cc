#include "learner/stats_server.h"

#include <chrono>
#include <cmath>

#include "common/least_recent.h"
#include "transport/envelope.h"

namespace xgdrl::learner {
namespace {

constexpr int64_t kMaxStatsMessageBytes = 1 << 16;
// Plausibility bounds: CarRacing returns stay within about +-2,000 (1,000
// for the tiles, x1.5 shaping, -100 off the playfield, -0.1 per frame), and
// episodes within a few thousand agent steps; frame_skip is at most 16.
constexpr double kMaxAbsEpisodeReturn = 1e5;
constexpr uint32_t kMaxEpisodeLength = 100000;
constexpr uint32_t kMaxFrameSkip = 16;

bool FiniteOrAbsent(bool has, double value) {
  return !has || std::isfinite(value);
}

}  // namespace

Status ValidateEpisodeStats(const proto::EpisodeStats& s) {
  if (!std::isfinite(s.episode_return()) ||
      std::fabs(s.episode_return()) > kMaxAbsEpisodeReturn) {
    return InvalidArgumentError(
        "EpisodeStats.episode_return is not finite or outside +-1e5");
  }
  if (s.length() < 1 || s.length() > kMaxEpisodeLength) {
    return InvalidArgumentError("EpisodeStats.length must be in [1, 1e5]");
  }
  // The learner's frame count drives epsilon and the frame budget: a forged
  // count must not be able to end exploration or training.
  if (s.frames() > uint64_t{kMaxFrameSkip} * s.length()) {
    return InvalidArgumentError(
        "EpisodeStats.frames exceeds 16 frames per agent step");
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
      const std::pair<uint32_t, uint64_t> key{stats.actor_id(),
                                              stats.incarnation()};
      auto it = streams_.find(key);
      if (it == streams_.end()) {
        // A stream not seen yet (or forgotten) starts where the actor is.
        if (streams_.size() >= kMaxStreams) {
          EraseLeastRecent(&streams_,
                           [](const StreamEpisodes& s) { return s.last_seen; });
        }
        it = streams_.emplace(key, StreamEpisodes{stats.episode(), 0}).first;
      }
      StreamEpisodes& stream = it->second;
      stream.last_seen = ++clock_;
      if (stats.episode() < stream.next) {
        ++duplicates_;
        ack->set_message("duplicate");
        return reply;
      }
      if (stats.episode() - stream.next > kMaxEpisodeGap) {
        return transport::MakeErrorEnvelope(
            request.request_id(),
            OutOfRangeError("episode " + std::to_string(stats.episode()) +
                            " is more than " + std::to_string(kMaxEpisodeGap) +
                            " ahead of this stream's next episode " +
                            std::to_string(stream.next)));
      }
      stream.next = uint64_t{stats.episode()} + 1;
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
