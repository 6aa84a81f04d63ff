// Envelope encoding for the wire (proto/wire.proto): one serialized
// xgdrl.proto.Envelope per ZeroMQ frame, stamped with kProtocolVersion.
// Decoding validates the size, the bytes, the version and that a body is set,
// and returns InvalidArgument otherwise; it never aborts on peer input.
// Thread-compatible (pure functions).
#ifndef XGDRL_TRANSPORT_ENVELOPE_H_
#define XGDRL_TRANSPORT_ENVELOPE_H_

#include <chrono>
#include <cstddef>
#include <cstdint>
#include <string>

#include "common/status.h"
#include "proto/wire.pb.h"
#include "transport/socket.h"

namespace xgdrl::transport {

inline constexpr uint32_t kProtocolVersion = 1;

// Serializes `envelope` with protocol_version = kProtocolVersion.
std::string EncodeEnvelope(proto::Envelope envelope);

// Parses and validates one frame. `max_bytes` bounds the accepted size.
StatusOr<proto::Envelope> DecodeEnvelope(const void* data, size_t size,
                                         size_t max_bytes);

// An ErrorReply envelope carrying `status` (must not be OK).
proto::Envelope MakeErrorEnvelope(uint64_t request_id, const Status& status);

// The Status an ErrorReply stands for (unknown codes map to Internal).
Status StatusFromErrorReply(const proto::ErrorReply& error);

// DEALER helpers: send an envelope; wait at most `timeout` for one and
// decode it. An ErrorReply is returned as the envelope (callers decide).
Status SendEnvelope(Socket* socket, proto::Envelope envelope);
StatusOr<proto::Envelope> ReceiveEnvelope(Socket* socket,
                                          std::chrono::milliseconds timeout,
                                          size_t max_bytes);

}  // namespace xgdrl::transport

#endif  // XGDRL_TRANSPORT_ENVELOPE_H_
