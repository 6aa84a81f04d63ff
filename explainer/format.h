// Human-readable and JSON renderings of explainer replies for the
// xgdrl-explain client. Pure functions; thread-safe.
#ifndef XGDRL_EXPLAINER_FORMAT_H_
#define XGDRL_EXPLAINER_FORMAT_H_

#include <string>

#include "google/protobuf/message.h"
#include "proto/explain.pb.h"

namespace xgdrl::explainer {

// The answer's text, then a table: action, Q, P learning, P introspection
// raw / rectified / normalised, markers for the greedy and asked action.
std::string FormatExplanation(const proto::Explanation& e);
// The reply's text (per action MC with interval and both estimates).
std::string FormatGroundTruth(const proto::GroundTruthReply& reply);
// Current rows (and history when present) as an aligned table.
std::string FormatResources(const proto::ResourcesReply& reply);
// Protobuf's JSON mapping (field names as in the .proto), one object.
std::string ToJson(const google::protobuf::Message& message);

}  // namespace xgdrl::explainer

#endif  // XGDRL_EXPLAINER_FORMAT_H_
