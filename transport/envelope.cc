#include "transport/envelope.h"

#include "transport/versioned_envelope.h"

namespace xgdrl::transport {

std::string EncodeEnvelope(proto::Envelope envelope) {
  envelope.set_protocol_version(kProtocolVersion);
  return envelope.SerializeAsString();
}

StatusOr<proto::Envelope> DecodeEnvelope(const void* data, size_t size,
                                         size_t max_bytes) {
  return DecodeVersionedEnvelope<proto::Envelope>(data, size, max_bytes,
                                                  kProtocolVersion);
}

proto::Envelope MakeErrorEnvelope(uint64_t request_id, const Status& status) {
  return MakeErrorReplyEnvelope<proto::Envelope>(request_id, status);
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
