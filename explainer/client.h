// ExplainClient: one DEALER connection to xgdrl-explainer and blocking
// request/reply calls with a deadline (proto/explain.proto).
//
// Call() stamps a fresh request_id, sends, and waits for the reply with that
// id (stale replies to earlier timed-out calls are skipped). An ErrorReply
// comes back as its Status; no reply within the timeout is
// DeadlineExceeded with a message saying the service may be down.
//
// Not thread-safe (one socket); use one client per thread. The Context is
// borrowed and must outlive the client.
#ifndef XGDRL_EXPLAINER_CLIENT_H_
#define XGDRL_EXPLAINER_CLIENT_H_

#include <chrono>
#include <cstdint>
#include <memory>
#include <string>

#include "common/status.h"
#include "proto/explain.pb.h"
#include "transport/socket.h"

namespace xgdrl::explainer {

class ExplainClient {
 public:
  static StatusOr<std::unique_ptr<ExplainClient>> Connect(
      transport::Context* context, const std::string& endpoint);

  // Sends `request` (any body) and returns the matching reply envelope.
  StatusOr<proto::ExplainEnvelope> Call(proto::ExplainEnvelope request,
                                        std::chrono::milliseconds timeout);

  // Typed helpers; each checks the reply's body type.
  StatusOr<proto::Explanation> Explain(const proto::ExplainRequest& request,
                                       std::chrono::milliseconds timeout);
  StatusOr<proto::GroundTruthReply> GroundTruth(
      const proto::GroundTruthRequest& request,
      std::chrono::milliseconds timeout);
  StatusOr<proto::ResourcesReply> Resources(
      const proto::ResourcesRequest& request,
      std::chrono::milliseconds timeout);
  StatusOr<proto::ExplainerStatus> GetStatus(std::chrono::milliseconds timeout);

  const std::string& endpoint() const { return endpoint_; }

 private:
  ExplainClient(transport::Socket socket, std::string endpoint)
      : socket_(std::move(socket)), endpoint_(std::move(endpoint)) {}

  transport::Socket socket_;
  std::string endpoint_;
  uint64_t next_id_ = 1;
};

}  // namespace xgdrl::explainer

#endif  // XGDRL_EXPLAINER_CLIENT_H_
