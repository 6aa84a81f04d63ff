// CarRacingEnv: the CarRacing-v3 environment an agent talks to: the
// simulator, the state renderer (env/render) and the paper's gray frame
// stack (env/image), behind Reset / Step.
//
//   XG_ASSIGN_OR_RETURN(auto env, CarRacingEnv::Create({}));
//   XG_RETURN_IF_ERROR(env->Reset(/*seed=*/0));
//   XG_ASSIGN_OR_RETURN(StepResult r, env->Step({0.0f, 1.0f, 0.0f}));
//   env->observation();   // 96x96x3 RGB after that step, as Gymnasium's obs
//   env->frames();        // last 3 gray frames (paper weights), oldest first
//
// With options.render = false no renderer is created and Step produces no
// image (physics-only rollouts, e.g. the explainer's cheap restores).
// Step(action, /*render_frame=*/false) skips the image of one step; the
// frame-skip wrapper (env_wrappers.h) uses it for its repeated steps. The
// frame stack receives exactly the rendered frames.
//
// Not thread-safe: one env per thread (the renderer owns a GL context).
#ifndef XGDRL_ENV_CAR_RACING_ENV_H_
#define XGDRL_ENV_CAR_RACING_ENV_H_

#include <cstdint>
#include <memory>
#include <vector>

#include "common/status.h"
#include "env/action.h"
#include "env/car_racing_sim.h"
#include "env/image/frame_stack.h"
#include "env/image/image.h"
#include "env/render/renderer.h"

namespace xgdrl::env {

struct EnvOptions {
  bool render = true;  // draw the 96x96 state every (rendered) step
  RenderOptions render_options;
  // Frames the state stack keeps (env/image/frame_stack.h). 1 is the plain
  // env; the roles pass their StateSpec's frame_stack (agent::CreateEnv).
  int frame_stack_depth = 1;
  GrayWeights gray_weights = GrayWeights::kPaper;
};

// A restorable env state: the sim snapshot plus the images of that moment.
struct EnvSnapshot {
  SimSnapshot sim;
  std::vector<uint8_t> observation;
  FrameStack frames;
  bool frames_valid = false;
};

class CarRacingEnv {
 public:
  // Fails if options are invalid or the renderer cannot start.
  static StatusOr<std::unique_ptr<CarRacingEnv>> Create(
      const EnvOptions& options);

  Status Reset(uint64_t seed);
  void Reset(std::shared_ptr<const Track> track);

  // One 0.02 s step (CarRacingSim::Step errors pass through). Renders when
  // options.render and render_frame are both true.
  StatusOr<StepResult> Step(const Action& action, bool render_frame = true);

  // The last rendered state image (kStateBytes, HxWx3 RGB); empty if
  // nothing has been rendered since Reset. Stale if the last Step did not
  // render (see last_step_rendered()).
  const std::vector<uint8_t>& observation() const { return observation_; }
  bool last_step_rendered() const { return last_rendered_; }
  // The gray frame stack (FrameStack::WriteFloat gives the network input).
  // REQUIRES: frames_valid().
  const FrameStack& frames() const { return frames_; }
  bool frames_valid() const { return frames_valid_; }

  // Renders the current state if the last Step skipped its image (and
  // pushes it onto the frame stack); a no-op if it was rendered.
  // FailedPrecondition when options.render is off or before Reset.
  Status RenderLastStep();

  // Gymnasium's 600x400 rgb_array view of the current state (with skid
  // trails). Starts the renderer if rendering was off.
  Status RenderHuman(std::vector<uint8_t>* rgb);

  EnvSnapshot Snapshot() const;
  // Bitwise the state of the snapshot, images included; no rendering.
  Status Restore(const EnvSnapshot& snapshot);

  CarRacingSim& sim() { return sim_; }
  const CarRacingSim& sim() const { return sim_; }
  const EnvOptions& options() const { return options_; }

 private:
  explicit CarRacingEnv(const EnvOptions& options);
  Status EnsureRenderer();
  Status RenderObservation();

  EnvOptions options_;
  CarRacingSim sim_;
  std::unique_ptr<SceneRenderer> renderer_;
  std::vector<uint8_t> observation_;
  std::vector<uint8_t> gray_;
  FrameStack frames_;
  bool frames_valid_ = false;
  bool last_rendered_ = false;
};

}  // namespace xgdrl::env

#endif  // XGDRL_ENV_CAR_RACING_ENV_H_
