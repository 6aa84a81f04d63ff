#include "transport/weights_subscriber.h"

#include <chrono>
#include <utility>
#include <vector>

#include "transport/envelope.h"
#include "transport/wire_limits.h"

namespace xgdrl::transport {

StatusOr<WeightsSubscriber> WeightsSubscriber::Connect(
    Context* context, const std::string& endpoint) {
  SocketOptions options;
  options.conflate = true;
  options.max_message_bytes = kMaxWeightsMessageBytes;
  XG_ASSIGN_OR_RETURN(Socket socket,
                      Socket::Create(context, SocketKind::kSub, options));
  XG_RETURN_IF_ERROR(socket.Connect(endpoint));
  return WeightsSubscriber(std::move(socket));
}

StatusOr<std::optional<proto::WeightsUpdate>> WeightsSubscriber::Poll() {
  StatusOr<std::vector<zmq::message_t>> frames =
      socket_.Receive(std::chrono::milliseconds(0));
  if (frames.status().code() == StatusCode::kDeadlineExceeded) {
    return std::optional<proto::WeightsUpdate>();
  }
  XG_RETURN_IF_ERROR(frames.status());
  if (frames->size() != 1) {
    return InvalidArgumentError("weights message of " +
                                std::to_string(frames->size()) + " frames");
  }
  XG_ASSIGN_OR_RETURN(
      proto::Envelope envelope,
      DecodeEnvelope((*frames)[0].data(), (*frames)[0].size(),
                     static_cast<size_t>(kMaxWeightsMessageBytes)));
  if (!envelope.has_weights()) {
    return InvalidArgumentError("weights message without a WeightsUpdate body");
  }
  return std::optional<proto::WeightsUpdate>(
      std::move(*envelope.mutable_weights()));
}

}  // namespace xgdrl::transport
