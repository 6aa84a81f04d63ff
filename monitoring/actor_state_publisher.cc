#include "monitoring/actor_state_publisher.h"

#include <utility>

#include "transport/frame_codec.h"

namespace xgdrl::monitoring {

StatusOr<std::unique_ptr<ActorStatePublisher>> ActorStatePublisher::Create(
    const ActorStatePublisherOptions& options) {
  if (!(options.period_s >= 0)) {
    return InvalidArgumentError("actor state publisher: period_s < 0");
  }
  if (options.png_level < 0 || options.png_level > 9) {
    return InvalidArgumentError("actor state publisher: png_level not 0..9");
  }
  ReportSenderOptions sender_options;
  sender_options.endpoint = options.endpoint;
  sender_options.curve = options.curve;
  // Only the newest state matters; a short queue bounds stale work.
  sender_options.max_queue = 2;
  sender_options.send_hwm = 4;
  XG_ASSIGN_OR_RETURN(std::unique_ptr<ReportSender> sender,
                      ReportSender::Create(sender_options));
  ActorStatePublisherOptions resolved = options;
  if (!resolved.clock) resolved.clock = [] { return Clock::now(); };
  return std::unique_ptr<ActorStatePublisher>(
      new ActorStatePublisher(resolved, std::move(sender)));
}

ActorStatePublisher::ActorStatePublisher(
    const ActorStatePublisherOptions& options,
    std::unique_ptr<ReportSender> sender)
    : options_(options), sender_(std::move(sender)) {}

bool ActorStatePublisher::Due() const {
  if (!has_published_) return true;
  return options_.clock() - last_ >=
         std::chrono::duration<double>(options_.period_s);
}

bool ActorStatePublisher::Publish(ActorStateData data) {
  has_published_ = true;
  last_ = options_.clock();
  ++published_;
  auto shared = std::make_shared<ActorStateData>(std::move(data));
  ActorStatePublisherOptions options = options_;
  options.clock = nullptr;  // the builder needs no clock
  return sender_->EnqueueBuilder(
      [options, shared]() -> StatusOr<proto::ExplainEnvelope> {
        proto::ExplainEnvelope envelope;
        XG_ASSIGN_OR_RETURN(*envelope.mutable_actor_state(),
                            BuildState(options, *shared));
        return envelope;
      });
}

StatusOr<proto::ActorState> ActorStatePublisher::BuildState(
    const ActorStatePublisherOptions& options, const ActorStateData& data) {
  proto::ActorState state;
  state.set_actor_id(options.actor_id);
  state.set_incarnation(options.incarnation);
  const size_t pixels = size_t{data.frame_size} * data.frame_size;
  for (size_t i = 0; i < data.frames.size(); ++i) {
    if (data.frames[i].size() != pixels) {
      return InvalidArgumentError("actor state frame " + std::to_string(i) +
                                  " holds " +
                                  std::to_string(data.frames[i].size()) +
                                  " bytes, expected " + std::to_string(pixels));
    }
    proto::Frame* frame = state.add_frames();
    frame->set_frame_id(i);
    XG_RETURN_IF_ERROR(transport::EncodeGrayFrame(
        data.frames[i].data(), data.frame_size, data.frame_size,
        proto::FRAME_PNG_GRAY8, options.png_level, frame));
  }
  proto::EpisodeSnapshot* snapshot = state.mutable_snapshot();
  if (data.track_file.empty()) {
    snapshot->set_track_seed(data.track_seed);
  } else {
    snapshot->set_track_file(data.track_file);
  }
  snapshot->mutable_actions()->Add(data.actions.begin(), data.actions.end());
  *snapshot->mutable_env() = data.env;
  state.set_epsilon(data.epsilon);
  state.set_episode(data.episode);
  state.set_step(data.step);
  state.set_weights_version(data.weights_version);
  state.set_running_return(data.running_return);
  if (data.tiles_left_behind >= 0) {
    state.set_tiles_left_behind(static_cast<uint32_t>(data.tiles_left_behind));
  }
  if (data.lap_left >= 0) state.set_lap_left(data.lap_left);
  return state;
}

}  // namespace xgdrl::monitoring
