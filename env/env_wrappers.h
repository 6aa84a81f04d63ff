// Wrappers over CarRacingEnv for agents.
//
// FrameSkipEnv repeats one action `repeat` times (the paper: SKIP_FRAMES 2,
// i.e. repeat 3), sums the rewards, stops early when the episode ends, and
// renders only the last executed step, so the frame stack sees one frame per
// agent step.
//
// PaperProtocol is the andywu0913 / Portugal et al. training protocol on top
// of a FrameSkipEnv (car_racing.md 8); it is opt-in and changes nothing
// unless used: the summed reward is x1.5 when gas == 1 and brake == 0, and
// the episode ends early after 25 consecutive negative agent-step rewards
// past agent step 100, or as soon as the shaped total drops below 0 (each
// rule switchable), or after max_env_frames env frames if set. Early ends
// are reported as early_stop (the paper stores them with done = false).
//
// Optionally (training shaping, not the paper's) the protocol charges
// skipped_tile_penalty for every tile the car leaves behind unvisited
// (TileSkipCounter below): Gymnasium's lap needs every tile, so the lap then
// ends only when the car passes the tile again, most of a lap later (often
// past the time limit), a cost the tile's own reward (1000/N) barely shows.
//
// Both hold a non-owning pointer to the env, which must outlive them. Not
// thread-safe.
#ifndef XGDRL_ENV_ENV_WRAPPERS_H_
#define XGDRL_ENV_ENV_WRAPPERS_H_

#include <algorithm>

#include "common/status.h"
#include "env/car_racing_env.h"

namespace xgdrl::env {

struct SkipStepResult {
  double reward = 0;  // sum over the executed env steps
  bool terminated = false;
  bool truncated = false;
  bool lap_finished = false;
  int env_steps = 0;  // 1..repeat
  bool done() const { return terminated || truncated; }
};

class FrameSkipEnv {
 public:
  // REQUIRES: env != nullptr, repeat >= 1.
  FrameSkipEnv(CarRacingEnv* env, int repeat);

  // Errors of the first env step pass through (the state is unchanged
  // then); a later one cannot happen because the action was accepted.
  StatusOr<SkipStepResult> Step(const Action& action);

  CarRacingEnv* env() { return env_; }
  int repeat() const { return repeat_; }

 private:
  CarRacingEnv* env_;
  int repeat_;
};

// Counts tiles left behind: an unvisited tile more than `window` indices
// below the furthest tile the car has reached. The furthest tile follows
// the visited tiles forward only, each at most `max_jump` indices past the
// last (as far as they chain in one Update), so a car
// that crosses to a far part of the track (or spins onto the tiles behind
// the start) does not condemn everything in between; the last `window`
// tiles are never judged (the lap ends on them). Tiles visited late (on the
// next time round) are not un-counted: the penalty is charged at the
// moment of the skip, where the agent can learn what caused it.
class TileSkipCounter {
 public:
  // REQUIRES: window >= 0, max_jump >= 1.
  TileSkipCounter(int window, int max_jump);
  // Starts an episode; tiles 0 and 1 are visited at reset (car_racing.md).
  void Reset();
  // Tiles newly left behind since the last call. visited(i) for i in
  // [0, num_tiles) says whether tile i was visited.
  template <typename Visited>
  int Update(int num_tiles, const Visited& visited) {
    for (bool moved = true; moved;) {
      moved = false;
      const int from = furthest_;
      for (int i = std::min(from + max_jump_, num_tiles - 1); i > from; --i) {
        if (visited(i)) {
          furthest_ = i;
          moved = true;
          break;
        }
      }
    }
    int skipped = 0;
    for (; judged_ < furthest_ - window_; ++judged_) {
      if (!visited(judged_ + 1)) ++skipped;
    }
    return skipped;
  }
  int furthest() const { return furthest_; }

 private:
  int window_;
  int max_jump_;
  int furthest_ = 1;  // the furthest tile reached
  int judged_ = 1;    // tiles [0, judged_] have been judged
};

// TilesLeftBehind's defaults, as the explainer and xgdrl-eval report it;
// the training penalty has its own (ProtocolOptions).
inline constexpr int kTilesBehindWindow = 3;
inline constexpr int kTilesBehindMaxJump = 50;

// Tiles left behind in sim's current state, judged from the visited tiles
// alone: one Update of a fresh TileSkipCounter. The same count as a counter
// that watched the episode, unless the car once jumped further than
// max_jump.
int TilesLeftBehind(const CarRacingSim& sim, int window = kTilesBehindWindow,
                    int max_jump = kTilesBehindMaxJump);

// The part of the lap still to drive before it can end, as a fraction of
// the track's tiles, in [0, 1): from the furthest tile reached (a
// TileSkipCounter's) to the last tile, and, when tiles were left behind,
// on round to the furthest of them (Gymnasium's lap needs every tile). At
// reset it is (n - 2) / n. Tiles within `window` of the furthest count as
// still ahead. 0 when num_tiles < 1. The success network's second side
// input, beside the time left (learner.success_p.lap_input).
template <typename Visited>
float LapLeftFraction(int num_tiles, const Visited& visited,
                      int window = kTilesBehindWindow,
                      int max_jump = kTilesBehindMaxJump) {
  if (num_tiles < 1) return 0.0f;
  TileSkipCounter counter(window, max_jump);
  counter.Reset();
  counter.Update(num_tiles, visited);
  const int furthest = std::min(counter.furthest(), num_tiles - 1);
  int tiles = num_tiles - 1 - furthest;
  for (int i = furthest - window; i >= 2; --i) {
    if (!visited(i)) {
      tiles = num_tiles - furthest + i;  // round the start, on to tile i
      break;
    }
  }
  return static_cast<float>(tiles) / static_cast<float>(num_tiles);
}
float LapLeftFraction(const CarRacingSim& sim);

struct ProtocolOptions {
  int repeat = 3;                  // SKIP_FRAMES + 1
  double full_gas_bonus = 1.5;     // reward factor for gas 1, brake 0
  int negative_grace_steps = 100;  // agent steps before counting negatives
  int negative_patience = 25;      // consecutive negatives that end it; 0: off
  bool end_on_negative_return = true;  // end when the shaped total < 0
  int max_env_frames = 0;  // end once this many env frames ran; 0: no limit
  // Reward charged per tile left behind (TileSkipCounter); 0: off. It is
  // not counted in the total that end_on_negative_return watches.
  double skipped_tile_penalty = 0;
  int skipped_tile_window = 3;     // tiles behind the furthest one
  int skipped_tile_max_jump = 50;  // tiles the furthest one may advance
  // At most this many tiles are charged per agent step, so one big
  // shortcut costs about what leaving the playfield does (-100).
  int skipped_tile_max_charge = 5;
};

struct ProtocolStepResult {
  double reward = 0;      // shaped: what the learner stores
  double raw_reward = 0;  // summed env reward
  bool terminated = false;
  bool truncated = false;
  bool lap_finished = false;
  bool early_stop = false;  // ended by the protocol, not the env
  int env_steps = 0;        // env steps executed, 1..repeat
  int tiles_skipped = 0;    // tiles left behind by this step (if counted)
  bool done() const { return terminated || truncated || early_stop; }
};

class PaperProtocol {
 public:
  // REQUIRES: env != nullptr, options.repeat >= 1.
  PaperProtocol(CarRacingEnv* env, const ProtocolOptions& options = {});

  // Starts counting for a new episode; call after env->Reset().
  void BeginEpisode();
  // FailedPrecondition once the protocol ended the episode.
  StatusOr<ProtocolStepResult> Step(const Action& action);

  int agent_steps() const { return agent_step_; }
  int env_frames() const { return env_frames_; }  // this episode's
  double shaped_total() const { return total_; }
  int tiles_skipped() const { return tiles_skipped_; }  // this episode's

 private:
  FrameSkipEnv skip_;
  ProtocolOptions options_;
  TileSkipCounter skips_;
  int tiles_skipped_ = 0;
  double total_before_penalties_ = 0;
  int agent_step_ = 0;  // agent steps taken (time_frame_counter - 1)
  int env_frames_ = 0;
  int negative_run_ = 0;
  double total_ = 0;
  bool ended_ = false;
};

}  // namespace xgdrl::env

#endif  // XGDRL_ENV_ENV_WRAPPERS_H_
