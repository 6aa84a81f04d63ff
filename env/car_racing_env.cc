#include "env/car_racing_env.h"

namespace xgdrl::env {

CarRacingEnv::CarRacingEnv(const EnvOptions& options)
    : options_(options),
      frames_(options.frame_stack_depth, kStateWidth, kStateHeight) {}

StatusOr<std::unique_ptr<CarRacingEnv>> CarRacingEnv::Create(
    const EnvOptions& options) {
  if (options.frame_stack_depth < 1) {
    return InvalidArgumentError("frame_stack_depth must be >= 1, got " +
                                std::to_string(options.frame_stack_depth));
  }
  std::unique_ptr<CarRacingEnv> env(new CarRacingEnv(options));
  if (options.render) XG_RETURN_IF_ERROR(env->EnsureRenderer());
  return env;
}

Status CarRacingEnv::EnsureRenderer() {
  if (renderer_ != nullptr) return Status::Ok();
  XG_ASSIGN_OR_RETURN(renderer_,
                      SceneRenderer::Create(options_.render_options));
  return Status::Ok();
}

Status CarRacingEnv::RenderObservation() {
  observation_.resize(kStateBytes);
  renderer_->RenderState(sim_.scene(), observation_.data());
  XG_RETURN_IF_ERROR(ToGray(observation_, kStateWidth, kStateHeight,
                            options_.gray_weights, &gray_));
  if (frames_valid_) return frames_.Push(gray_);
  XG_RETURN_IF_ERROR(frames_.Reset(gray_));  // 3 copies of the reset frame
  frames_valid_ = true;
  return Status::Ok();
}

Status CarRacingEnv::Reset(uint64_t seed) {
  XG_ASSIGN_OR_RETURN(Track track, GenerateTrack(seed));
  Reset(std::make_shared<const Track>(std::move(track)));
  return Status::Ok();
}

void CarRacingEnv::Reset(std::shared_ptr<const Track> track) {
  sim_.Reset(std::move(track));
  observation_.clear();
  frames_valid_ = false;
  last_rendered_ = false;
  if (options_.render) {
    // The renderer exists (Create); a failure here is a broken invariant.
    const Status s = RenderObservation();
    XG_CHECK(s.ok()) << s;
    last_rendered_ = true;
  }
}

StatusOr<StepResult> CarRacingEnv::Step(const Action& action,
                                        bool render_frame) {
  XG_ASSIGN_OR_RETURN(StepResult r, sim_.Step(action));
  last_rendered_ = options_.render && render_frame;
  if (last_rendered_) XG_RETURN_IF_ERROR(RenderObservation());
  return r;
}

Status CarRacingEnv::RenderLastStep() {
  if (!options_.render) {
    return FailedPreconditionError("rendering is off for this env");
  }
  if (!sim_.has_episode()) {
    return FailedPreconditionError("RenderLastStep before Reset");
  }
  if (last_rendered_) return Status::Ok();
  XG_RETURN_IF_ERROR(RenderObservation());
  last_rendered_ = true;
  return Status::Ok();
}

Status CarRacingEnv::RenderHuman(std::vector<uint8_t>* rgb) {
  if (!sim_.has_episode())
    return FailedPreconditionError("RenderHuman before Reset");
  XG_RETURN_IF_ERROR(EnsureRenderer());
  rgb->resize(kHumanBytes);
  return renderer_->RenderHuman(sim_.scene(), rgb->data());
}

EnvSnapshot CarRacingEnv::Snapshot() const {
  return EnvSnapshot{sim_.Snapshot(), observation_, frames_, frames_valid_};
}

Status CarRacingEnv::Restore(const EnvSnapshot& snapshot) {
  if (snapshot.frames_valid &&
      snapshot.frames.depth() != options_.frame_stack_depth) {
    return InvalidArgumentError("snapshot frame stack depth " +
                                std::to_string(snapshot.frames.depth()) +
                                " does not match this env's " +
                                std::to_string(options_.frame_stack_depth));
  }
  XG_RETURN_IF_ERROR(sim_.Restore(snapshot.sim));
  observation_ = snapshot.observation;
  frames_ = snapshot.frames;
  frames_valid_ = snapshot.frames_valid;
  last_rendered_ = !observation_.empty();
  return Status::Ok();
}

}  // namespace xgdrl::env
