#include "transport/envelope.h"

#include <limits>

namespace xgdrl::transport {

std::string EncodeEnvelope(proto::Envelope envelope) {
  envelope.set_protocol_version(kProtocolVersion);
  return envelope.SerializeAsString();
}

StatusOr<proto::Envelope> DecodeEnvelope(const void* data, size_t size,
                                         size_t max_bytes) {
  if (size > max_bytes) {
    return InvalidArgumentError("envelope of " + std::to_string(size) +
                                " bytes exceeds the limit of " +
                                std::to_string(max_bytes));
  }
  if (size > static_cast<size_t>(std::numeric_limits<int>::max())) {
    return InvalidArgumentError("envelope too large for protobuf");
  }
  proto::Envelope envelope;
  if (!envelope.ParseFromArray(data, static_cast<int>(size))) {
    return InvalidArgumentError("malformed envelope (" + std::to_string(size) +
                                " bytes do not parse)");
  }
  if (envelope.protocol_version() != kProtocolVersion) {
    return InvalidArgumentError(
        "protocol version " + std::to_string(envelope.protocol_version()) +
        ", expected " + std::to_string(kProtocolVersion));
  }
  if (envelope.body_case() == proto::Envelope::BODY_NOT_SET) {
    return InvalidArgumentError("envelope without a body");
  }
  return envelope;
}

proto::Envelope MakeErrorEnvelope(uint64_t request_id, const Status& status) {
  XG_CHECK(!status.ok()) << "error envelope for an OK status";
  proto::Envelope envelope;
  envelope.set_request_id(request_id);
  envelope.mutable_error()->set_code(StatusCodeName(status.code()));
  envelope.mutable_error()->set_message(status.message());
  return envelope;
}

Status StatusFromErrorReply(const proto::ErrorReply& error) {
  for (StatusCode code :
       {StatusCode::kInvalidArgument, StatusCode::kNotFound,
        StatusCode::kOutOfRange, StatusCode::kFailedPrecondition,
        StatusCode::kDataLoss, StatusCode::kDeadlineExceeded,
        StatusCode::kUnavailable, StatusCode::kCancelled, StatusCode::kInternal,
        StatusCode::kPermissionDenied}) {
    if (error.code() == StatusCodeName(code)) {
      return Status(code, error.message());
    }
  }
  return InternalError(error.code() + ": " + error.message());
}

Status SendEnvelope(Socket* socket, proto::Envelope envelope) {
  return socket->Send(EncodeEnvelope(std::move(envelope)));
}

StatusOr<proto::Envelope> ReceiveEnvelope(Socket* socket,
                                          std::chrono::milliseconds timeout,
                                          size_t max_bytes) {
  XG_ASSIGN_OR_RETURN(std::vector<zmq::message_t> frames,
                      socket->Receive(timeout));
  if (frames.size() != 1) {
    return InvalidArgumentError("expected 1 frame, got " +
                                std::to_string(frames.size()));
  }
  return DecodeEnvelope(frames[0].data(), frames[0].size(), max_bytes);
}

}  // namespace xgdrl::transport
