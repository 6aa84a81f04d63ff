#include "env/env_wrappers.h"

namespace xgdrl::env {

FrameSkipEnv::FrameSkipEnv(CarRacingEnv* env, int repeat)
    : env_(env), repeat_(repeat) {
  XG_CHECK(env_ != nullptr);
  XG_CHECK(repeat_ >= 1) << "repeat " << repeat_;
}

StatusOr<SkipStepResult> FrameSkipEnv::Step(const Action& action) {
  SkipStepResult out;
  for (int i = 0; i < repeat_; ++i) {
    // Render the last repeat, or the step that ends the episode; the end is
    // known only afterwards, so an early end renders after the fact.
    const bool last = i == repeat_ - 1;
    XG_ASSIGN_OR_RETURN(StepResult r, env_->Step(action, last));
    out.reward += r.reward;
    out.env_steps += 1;
    out.terminated = r.terminated;
    out.truncated = r.truncated;
    out.lap_finished = r.lap_finished;
    if (r.done()) {
      if (!last && env_->options().render) {
        XG_RETURN_IF_ERROR(env_->RenderLastStep());
      }
      break;
    }
  }
  return out;
}

TileSkipCounter::TileSkipCounter(int window, int max_jump)
    : window_(window), max_jump_(max_jump) {
  XG_CHECK(window_ >= 0) << "window " << window_;
  XG_CHECK(max_jump_ >= 1) << "max_jump " << max_jump_;
}

void TileSkipCounter::Reset() {
  furthest_ = 1;
  judged_ = 1;
}

int TilesLeftBehind(const CarRacingSim& sim, int window, int max_jump) {
  const int n = sim.tiles_total();
  if (n == 0) return 0;
  auto visited = [&sim](int i) { return sim.tile_visited(i); };
  TileSkipCounter counter(window, max_jump);
  counter.Reset();
  return counter.Update(n, visited);
}

float LapLeftFraction(const CarRacingSim& sim) {
  auto visited = [&sim](int i) { return sim.tile_visited(i); };
  return LapLeftFraction(sim.tiles_total(), visited);
}

PaperProtocol::PaperProtocol(CarRacingEnv* env, const ProtocolOptions& options)
    : skip_(env, options.repeat),
      options_(options),
      skips_(options.skipped_tile_window, options.skipped_tile_max_jump) {}

void PaperProtocol::BeginEpisode() {
  agent_step_ = 0;
  env_frames_ = 0;
  negative_run_ = 0;
  total_ = 0;
  total_before_penalties_ = 0;
  tiles_skipped_ = 0;
  skips_.Reset();
  ended_ = false;
}

StatusOr<ProtocolStepResult> PaperProtocol::Step(const Action& action) {
  if (ended_) {
    return FailedPreconditionError(
        "the protocol ended this episode; Reset the env and BeginEpisode");
  }
  XG_ASSIGN_OR_RETURN(SkipStepResult s, skip_.Step(action));
  agent_step_ += 1;  // the paper's time_frame_counter for this step
  env_frames_ += s.env_steps;
  ProtocolStepResult out;
  out.raw_reward = s.reward;
  out.terminated = s.terminated;
  out.truncated = s.truncated;
  out.lap_finished = s.lap_finished;
  out.env_steps = s.env_steps;
  negative_run_ = (agent_step_ > options_.negative_grace_steps && s.reward < 0)
                      ? negative_run_ + 1
                      : 0;
  out.reward = s.reward;
  if (action.gas == 1.0f && action.brake == 0.0f) {
    out.reward *= options_.full_gas_bonus;
  }
  total_before_penalties_ += out.reward;
  if (options_.skipped_tile_penalty > 0) {
    const CarRacingSim& sim = skip_.env()->sim();
    out.tiles_skipped = skips_.Update(
        sim.tiles_total(), [&sim](int i) { return sim.tile_visited(i); });
    tiles_skipped_ += out.tiles_skipped;
    out.reward -= options_.skipped_tile_penalty *
                  std::min(out.tiles_skipped, options_.skipped_tile_max_charge);
  }
  total_ += out.reward;
  const bool negative_streak = options_.negative_patience > 0 &&
                               negative_run_ >= options_.negative_patience;
  const bool negative_total =
      options_.end_on_negative_return && total_before_penalties_ < 0;
  const bool time_limit =
      options_.max_env_frames > 0 && env_frames_ >= options_.max_env_frames;
  out.early_stop =
      !s.done() && (negative_streak || negative_total || time_limit);
  ended_ = out.done();
  return out;
}

}  // namespace xgdrl::env
