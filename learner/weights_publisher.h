// The learner's PUB socket for weights (Endpoints.weights).
//
// Each broadcast is one Envelope{WeightsUpdate}:
//   version      = 1, 2, 3, ... (continues from a resumed checkpoint)
//   learner_step = updates applied when the copy was taken
//   network      = serialized proto::NnWeights of the online Q-network
//                  (nn/io/proto_convert.h, tensors as raw float32 bytes,
//                  NnWeights.version = version)
//   p_network    = the same for the online P-network; empty if not trained
//   q_ensemble   = the Q ensemble of a checkpoint resumed from, until the
//                  first update (Learner); empty otherwise
// Republish() resends the newest broadcast unchanged, for subscribers that
// connected after it (PUB drops messages for peers not yet connected).
//
// Sends never block (PUB drops for slow subscribers; actors use CONFLATE).
// Not thread-safe; the Context is borrowed.
#ifndef XGDRL_LEARNER_WEIGHTS_PUBLISHER_H_
#define XGDRL_LEARNER_WEIGHTS_PUBLISHER_H_

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "common/status.h"
#include "learner/update_core.h"
#include "proto/nn.pb.h"
#include "transport/socket.h"

namespace xgdrl::learner {

class WeightsPublisher {
 public:
  static StatusOr<std::unique_ptr<WeightsPublisher>> Create(
      transport::Context* context, const std::string& endpoint);

  const std::string& endpoint() const { return endpoint_; }

  // Serializes the online networks of `core` (and q_ensemble, if any) and
  // publishes them. env_frames: the frames of every episode counted
  // (WeightsUpdate.env_frames).
  Status Publish(uint64_t version, uint64_t learner_step, uint64_t env_frames,
                 UpdateCore* core,
                 const std::vector<proto::NnWeights>& q_ensemble = {});
  // Resends the last broadcast (no-op before the first).
  Status Republish();

  uint64_t last_version() const { return last_version_; }
  size_t last_bytes() const { return last_payload_.size(); }

 private:
  WeightsPublisher(transport::Socket socket, std::string endpoint)
      : socket_(std::move(socket)), endpoint_(std::move(endpoint)) {}

  transport::Socket socket_;
  std::string endpoint_;
  std::string last_payload_;
  uint64_t last_version_ = 0;
};

}  // namespace xgdrl::learner

#endif  // XGDRL_LEARNER_WEIGHTS_PUBLISHER_H_
