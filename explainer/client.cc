#include "explainer/client.h"

#include <utility>

#include "monitoring/explain_wire.h"
#include "transport/envelope.h"
#include "transport/wire_limits.h"

namespace xgdrl::explainer {

using Clock = std::chrono::steady_clock;

StatusOr<std::unique_ptr<ExplainClient>> ExplainClient::Connect(
    transport::Context* context, const std::string& endpoint) {
  transport::SocketOptions options;
  options.send_timeout_ms = 200;
  options.max_message_bytes = transport::kMaxExplainReplyBytes;
  XG_ASSIGN_OR_RETURN(transport::Socket socket,
                      transport::Socket::Create(
                          context, transport::SocketKind::kDealer, options));
  XG_RETURN_IF_ERROR(socket.Connect(endpoint));
  return std::unique_ptr<ExplainClient>(
      new ExplainClient(std::move(socket), endpoint));
}

StatusOr<proto::ExplainEnvelope> ExplainClient::Call(
    proto::ExplainEnvelope request, std::chrono::milliseconds timeout) {
  const uint64_t id = next_id_++;
  request.set_request_id(id);
  Status sent = socket_.Send(monitoring::EncodeExplainEnvelope(request));
  if (!sent.ok()) {
    return UnavailableError("cannot send to the explainer at " + endpoint_ +
                            ": " + sent.message());
  }
  const auto deadline = Clock::now() + timeout;
  for (;;) {
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(
        deadline - Clock::now());
    if (left.count() <= 0) break;
    StatusOr<std::vector<zmq::message_t>> frames = socket_.Receive(left);
    if (frames.status().code() == StatusCode::kDeadlineExceeded) break;
    XG_RETURN_IF_ERROR(frames.status());
    if (frames->size() != 1) continue;
    XG_ASSIGN_OR_RETURN(proto::ExplainEnvelope reply,
                        monitoring::DecodeExplainEnvelope(
                            (*frames)[0].data(), (*frames)[0].size(),
                            transport::kMaxExplainReplyBytes));
    if (reply.request_id() != id) continue;  // a late reply to an old call
    if (reply.body_case() == proto::ExplainEnvelope::kError) {
      return transport::StatusFromErrorReply(reply.error());
    }
    return reply;
  }
  return DeadlineExceededError("no answer from the explainer at " + endpoint_ +
                               " within " + std::to_string(timeout.count()) +
                               " ms: is xgdrl-explainer running there?");
}

namespace {
Status WrongReply(const proto::ExplainEnvelope& reply) {
  return InternalError("unexpected reply body " +
                       std::to_string(reply.body_case()));
}
}  // namespace

StatusOr<proto::Explanation> ExplainClient::Explain(
    const proto::ExplainRequest& request, std::chrono::milliseconds timeout) {
  proto::ExplainEnvelope envelope;
  *envelope.mutable_explain_request() = request;
  XG_ASSIGN_OR_RETURN(proto::ExplainEnvelope reply,
                      Call(std::move(envelope), timeout));
  if (!reply.has_explanation()) return WrongReply(reply);
  return std::move(*reply.mutable_explanation());
}

StatusOr<proto::GroundTruthReply> ExplainClient::GroundTruth(
    const proto::GroundTruthRequest& request,
    std::chrono::milliseconds timeout) {
  proto::ExplainEnvelope envelope;
  *envelope.mutable_ground_truth_request() = request;
  XG_ASSIGN_OR_RETURN(proto::ExplainEnvelope reply,
                      Call(std::move(envelope), timeout));
  if (!reply.has_ground_truth()) return WrongReply(reply);
  return std::move(*reply.mutable_ground_truth());
}

StatusOr<proto::ResourcesReply> ExplainClient::Resources(
    const proto::ResourcesRequest& request, std::chrono::milliseconds timeout) {
  proto::ExplainEnvelope envelope;
  *envelope.mutable_resources_request() = request;
  XG_ASSIGN_OR_RETURN(proto::ExplainEnvelope reply,
                      Call(std::move(envelope), timeout));
  if (!reply.has_resources()) return WrongReply(reply);
  return std::move(*reply.mutable_resources());
}

StatusOr<proto::ExplainerStatus> ExplainClient::GetStatus(
    std::chrono::milliseconds timeout) {
  proto::ExplainEnvelope envelope;
  envelope.mutable_status_request();
  XG_ASSIGN_OR_RETURN(proto::ExplainEnvelope reply,
                      Call(std::move(envelope), timeout));
  if (!reply.has_status()) return WrongReply(reply);
  return std::move(*reply.mutable_status());
}

}  // namespace xgdrl::explainer
