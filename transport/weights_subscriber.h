// WeightsSubscriber: the learner's weights broadcast (proto/wire.proto
// WeightsUpdate in an Envelope on the learner's PUB) as every consumer
// reads it: a SUB with ZMQ_CONFLATE, so only the newest update is kept,
// and messages capped at kMaxWeightsMessageBytes (transport/wire_limits.h).
// Reconnects on its own after a learner restart (ZeroMQ).
//
// Not thread-safe: one thread polls (a ZeroMQ socket).
#ifndef XGDRL_TRANSPORT_WEIGHTS_SUBSCRIBER_H_
#define XGDRL_TRANSPORT_WEIGHTS_SUBSCRIBER_H_

#include <optional>
#include <string>

#include "common/status.h"
#include "proto/wire.pb.h"
#include "transport/socket.h"

namespace xgdrl::transport {

class WeightsSubscriber {
 public:
  // Connects to the learner's weights PUB at `endpoint`.
  static StatusOr<WeightsSubscriber> Connect(Context* context,
                                             const std::string& endpoint);

  // Without waiting: the update that arrived (nullopt: nothing new).
  // InvalidArgument for a message that is not one Envelope with a
  // WeightsUpdate body (the caller counts and logs it, then polls on);
  // socket errors pass through.
  StatusOr<std::optional<proto::WeightsUpdate>> Poll();

  // For transport::PollReadable.
  Socket* socket() { return &socket_; }

 private:
  explicit WeightsSubscriber(Socket socket) : socket_(std::move(socket)) {}
  Socket socket_;
};

}  // namespace xgdrl::transport

#endif  // XGDRL_TRANSPORT_WEIGHTS_SUBSCRIBER_H_
