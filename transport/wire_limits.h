// Size limits of the messages xgdrl processes exchange, one set for every
// role (ZMQ_MAXMSGSIZE on the receiving socket and the decoder's bound).
#ifndef XGDRL_TRANSPORT_WIRE_LIMITS_H_
#define XGDRL_TRANSPORT_WIRE_LIMITS_H_

#include <cstdint>

namespace xgdrl::transport {

// A WeightsUpdate (learner PUB -> actors, explainer): Q, P and the success
// network; three Nature-body networks of float32 are about 20 MiB.
inline constexpr int64_t kMaxWeightsMessageBytes = int64_t{64} << 20;
// Replay <-> learner messages when replay.max_message_bytes is not set.
inline constexpr int64_t kDefaultReplayMessageBytes = int64_t{64} << 20;
// A reply of the explainer to its client (explanations with frames, the
// resource ledger).
inline constexpr int64_t kMaxExplainReplyBytes = int64_t{64} << 20;

}  // namespace xgdrl::transport

#endif  // XGDRL_TRANSPORT_WIRE_LIMITS_H_
