#include "monitoring/explain_wire.h"

#include <limits>

namespace xgdrl::monitoring {

std::string EncodeExplainEnvelope(proto::ExplainEnvelope envelope) {
  envelope.set_protocol_version(kExplainProtocolVersion);
  return envelope.SerializeAsString();
}

StatusOr<proto::ExplainEnvelope> DecodeExplainEnvelope(const void* data,
                                                       size_t size,
                                                       size_t max_bytes) {
  if (size > max_bytes) {
    return InvalidArgumentError("message of " + std::to_string(size) +
                                " bytes exceeds the limit of " +
                                std::to_string(max_bytes));
  }
  if (size > static_cast<size_t>(std::numeric_limits<int>::max())) {
    return InvalidArgumentError("message too large for protobuf");
  }
  proto::ExplainEnvelope envelope;
  if (!envelope.ParseFromArray(data, static_cast<int>(size))) {
    return InvalidArgumentError("malformed message (" + std::to_string(size) +
                                " bytes do not parse as ExplainEnvelope)");
  }
  if (envelope.protocol_version() != kExplainProtocolVersion) {
    return InvalidArgumentError(
        "protocol version " + std::to_string(envelope.protocol_version()) +
        ", expected " + std::to_string(kExplainProtocolVersion));
  }
  if (envelope.body_case() == proto::ExplainEnvelope::BODY_NOT_SET) {
    return InvalidArgumentError("message without a body");
  }
  return envelope;
}

proto::ExplainEnvelope MakeExplainError(uint64_t request_id,
                                        const Status& status) {
  XG_CHECK(!status.ok()) << "error reply for an OK status";
  proto::ExplainEnvelope envelope;
  envelope.set_request_id(request_id);
  envelope.mutable_error()->set_code(StatusCodeName(status.code()));
  envelope.mutable_error()->set_message(status.message());
  return envelope;
}

}  // namespace xgdrl::monitoring
