#include "learner/weights_publisher.h"

#include "nn/io/proto_convert.h"
#include "transport/envelope.h"

namespace xgdrl::learner {

StatusOr<std::unique_ptr<WeightsPublisher>> WeightsPublisher::Create(
    transport::Context* context, const std::string& endpoint) {
  transport::SocketOptions options;
  options.send_hwm = 4;  // weights are large; subscribers want the newest
  options.send_timeout_ms = 0;
  XG_ASSIGN_OR_RETURN(
      transport::Socket socket,
      transport::Socket::Create(context, transport::SocketKind::kPub, options));
  XG_RETURN_IF_ERROR(socket.Bind(endpoint));
  XG_ASSIGN_OR_RETURN(std::string bound, socket.LastEndpoint());
  return std::unique_ptr<WeightsPublisher>(
      new WeightsPublisher(std::move(socket), std::move(bound)));
}

Status WeightsPublisher::Publish(
    uint64_t version, uint64_t learner_step, uint64_t env_frames,
    UpdateCore* core, const std::vector<proto::NnWeights>& q_ensemble) {
  proto::Envelope envelope;
  proto::WeightsUpdate* update = envelope.mutable_weights();
  update->set_version(version);
  update->set_learner_step(learner_step);
  update->set_env_frames(env_frames);
  update->set_network(
      nn::WeightsToProto(core->q(), nn::TensorEncoding::kRawBytes, version)
          .SerializeAsString());
  if (core->has_p()) {
    update->set_p_network(
        nn::WeightsToProto(core->p(), nn::TensorEncoding::kRawBytes, version)
            .SerializeAsString());
  }
  if (core->has_s()) {
    update->set_p_success_network(
        nn::WeightsToProto(core->s(), nn::TensorEncoding::kRawBytes, version)
            .SerializeAsString());
  }
  for (proto::NnWeights member : q_ensemble) {
    member.set_version(version);
    update->add_q_ensemble(member.SerializeAsString());
  }
  last_payload_ = transport::EncodeEnvelope(std::move(envelope));
  last_version_ = version;
  return Republish();
}

Status WeightsPublisher::Republish() {
  if (last_payload_.empty()) return Status::Ok();
  return socket_.Send(last_payload_);
}

}  // namespace xgdrl::learner
