// Encoding of the explainer protocol (proto/explain.proto): one serialized
// xgdrl.proto.ExplainEnvelope per ZeroMQ frame, stamped with
// kExplainProtocolVersion. Decoding checks the size, the bytes, the version
// and that a body is set, and returns InvalidArgument otherwise; it never
// aborts on peer input. Pure functions; thread-safe.
#ifndef XGDRL_MONITORING_EXPLAIN_WIRE_H_
#define XGDRL_MONITORING_EXPLAIN_WIRE_H_

#include <cstddef>
#include <cstdint>
#include <string>

#include "common/status.h"
#include "proto/explain.pb.h"

namespace xgdrl::monitoring {

inline constexpr uint32_t kExplainProtocolVersion = 1;

// Serializes `envelope` with protocol_version = kExplainProtocolVersion.
std::string EncodeExplainEnvelope(proto::ExplainEnvelope envelope);

// Parses and validates one frame of at most max_bytes.
StatusOr<proto::ExplainEnvelope> DecodeExplainEnvelope(const void* data,
                                                       size_t size,
                                                       size_t max_bytes);

// An ErrorReply envelope for `status` (must not be OK).
proto::ExplainEnvelope MakeExplainError(uint64_t request_id,
                                        const Status& status);

}  // namespace xgdrl::monitoring

#endif  // XGDRL_MONITORING_EXPLAIN_WIRE_H_
