#include "monitoring/explain_wire.h"

#include "transport/versioned_envelope.h"

namespace xgdrl::monitoring {

std::string EncodeExplainEnvelope(proto::ExplainEnvelope envelope) {
  envelope.set_protocol_version(kExplainProtocolVersion);
  return envelope.SerializeAsString();
}

StatusOr<proto::ExplainEnvelope> DecodeExplainEnvelope(const void* data,
                                                       size_t size,
                                                       size_t max_bytes) {
  return transport::DecodeVersionedEnvelope<proto::ExplainEnvelope>(
      data, size, max_bytes, kExplainProtocolVersion);
}

proto::ExplainEnvelope MakeExplainError(uint64_t request_id,
                                        const Status& status) {
  return transport::MakeErrorReplyEnvelope<proto::ExplainEnvelope>(request_id,
                                                                   status);
}

}  // namespace xgdrl::monitoring
