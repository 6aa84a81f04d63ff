// The decoding every envelope of the protocols gets (proto/wire.proto
// Envelope, proto/explain.proto ExplainEnvelope): one serialized message per
// ZeroMQ frame with a protocol_version and a `body` oneof. Decoding checks
// the size, the bytes, the version and that a body is set, and returns
// InvalidArgument otherwise; it never aborts on peer input. Pure functions;
// thread-safe.
#ifndef XGDRL_TRANSPORT_VERSIONED_ENVELOPE_H_
#define XGDRL_TRANSPORT_VERSIONED_ENVELOPE_H_

#include <cstddef>
#include <cstdint>
#include <limits>
#include <string>

#include "common/check.h"
#include "common/status.h"

namespace xgdrl::transport {

// EnvelopeT: a generated message with protocol_version, body_case() and an
// `error` ErrorReply member of the body.
template <typename EnvelopeT>
StatusOr<EnvelopeT> DecodeVersionedEnvelope(const void* data, size_t size,
                                            size_t max_bytes,
                                            uint32_t version) {
  const std::string name = EnvelopeT::descriptor()->name();
  if (size > max_bytes) {
    return InvalidArgumentError(name + " of " + std::to_string(size) +
                                " bytes exceeds the limit of " +
                                std::to_string(max_bytes));
  }
  if (size > static_cast<size_t>(std::numeric_limits<int>::max())) {
    return InvalidArgumentError(name + " too large for protobuf");
  }
  EnvelopeT envelope;
  if (!envelope.ParseFromArray(data, static_cast<int>(size))) {
    return InvalidArgumentError("malformed " + name + " (" +
                                std::to_string(size) + " bytes do not parse)");
  }
  if (envelope.protocol_version() != version) {
    return InvalidArgumentError("protocol version " +
                                std::to_string(envelope.protocol_version()) +
                                ", expected " + std::to_string(version));
  }
  if (envelope.body_case() == EnvelopeT::BODY_NOT_SET) {
    return InvalidArgumentError(name + " without a body");
  }
  return envelope;
}

// An envelope whose body is the ErrorReply of `status` (must not be OK).
template <typename EnvelopeT>
EnvelopeT MakeErrorReplyEnvelope(uint64_t request_id, const Status& status) {
  XG_CHECK(!status.ok()) << "error reply for an OK status";
  EnvelopeT envelope;
  envelope.set_request_id(request_id);
  envelope.mutable_error()->set_code(StatusCodeName(status.code()));
  envelope.mutable_error()->set_message(status.message());
  return envelope;
}

}  // namespace xgdrl::transport

#endif  // XGDRL_TRANSPORT_VERSIONED_ENVELOPE_H_
