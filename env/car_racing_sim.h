// CarRacingSim: the CarRacing-v3 simulator without rendering: track, Box2D
// world, car, contact listener, reward, termination and truncation
// (car_racing.md 3-5). A renderer draws scene(); this class draws nothing.
//
//   CarRacingSim sim;
//   XG_RETURN_IF_ERROR(sim.Reset(/*seed=*/0));      // 319 tiles, 2 visited
//   XG_ASSIGN_OR_RETURN(StepResult r, sim.Step({0.0f, 1.0f, 0.0f}));
//
// Episode logic as Gymnasium CarRacing-v3 + TimeLimit(1000): reset banks
// 2000/N for tiles {0, 1}; each step gives -0.1 plus 1000/N per newly
// visited tile; leaving the playfield (|x| or |y| > 333.33) terminates with a
// reward of -100; visiting every tile terminates with lap_finished; the 1000th
// step is truncated. Stepping a finished episode is FailedPrecondition.
//
// Determinism: the same track and actions give bitwise the same states and
// rewards. Snapshot()/Restore() use that: a snapshot is the shared track plus
// the action log, and Restore rebuilds the world and replays the actions
// (physics only, ~tens of microseconds per logged step; see Restore).
//
// Box2D stays behind a pimpl. Not thread-safe; one sim per thread. Movable,
// not copyable.
#ifndef XGDRL_ENV_CAR_RACING_SIM_H_
#define XGDRL_ENV_CAR_RACING_SIM_H_

#include <cstdint>
#include <memory>
#include <vector>

#include "common/status.h"
#include "env/action.h"
#include "env/scene.h"
#include "env/track.h"

namespace xgdrl::env {

inline constexpr double kFps = 50;
inline constexpr double kDt = 1.0 / kFps;      // seconds per step
inline constexpr int kMaxEpisodeSteps = 1000;  // TimeLimit
inline constexpr double kLapCompletePercent = 0.95;

struct StepResult {
  double reward = 0;
  bool terminated = false;
  bool truncated = false;
  bool lap_finished = false;  // terminated because every tile was visited
  bool done() const { return terminated || truncated; }
};

// Everything needed to recreate an episode state exactly. Cheap to copy (the
// track is shared, the log is <= 1000 actions).
struct SimSnapshot {
  std::shared_ptr<const Track> track;
  std::vector<Action> actions;  // every Step since Reset, in order
};

class CarRacingSim {
 public:
  CarRacingSim();
  ~CarRacingSim();
  CarRacingSim(CarRacingSim&&) noexcept;
  CarRacingSim& operator=(CarRacingSim&&) noexcept;

  // Generates Gymnasium's track for the seed (numpy-exact), builds the world
  // and runs reset's action-less physics step (t = 0.02).
  Status Reset(uint64_t seed);
  // Same with a given track (e.g. read from a file). REQUIRES: track != null.
  void Reset(std::shared_ptr<const Track> track);

  // One 0.02 s step. InvalidArgument for a bad action, FailedPrecondition
  // before Reset or after the episode ended; the state is unchanged then.
  StatusOr<StepResult> Step(const Action& action);

  SimSnapshot Snapshot() const;
  // Rebuilds the snapshot's state: same later actions, bitwise same results.
  // Replays only the missing suffix when this sim is on the same track and
  // its log is a prefix of the snapshot's; otherwise resets and replays all.
  // InvalidArgument if the snapshot has no track or a logged action fails.
  Status Restore(const SimSnapshot& snapshot);

  // The picture for a renderer. Valid until the next Step/Reset/Restore.
  // REQUIRES: Reset was called.
  const Scene& scene();

  bool has_episode() const;
  const Track& track() const;  // REQUIRES: has_episode()
  std::shared_ptr<const Track> shared_track() const;
  double hull_x() const;
  double hull_y() const;
  double hull_angle() const;  // rad, CCW
  double speed() const;       // |hull linear velocity|, units/s
  int tiles_visited() const;
  int tiles_total() const;
  // Whether tile `index` (0 <= index < tiles_total()) was visited.
  bool tile_visited(int index) const;
  int steps() const;            // Step calls since Reset
  double t() const;             // seconds since reset (0.02 after Reset)
  double total_reward() const;  // sum of the rewards Step returned
  bool done() const;
  // Tile indices wheel w (0 FL, 1 FR, 2 RL, 3 RR) is touching.
  std::vector<int> wheel_tiles(int w) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace xgdrl::env

#endif  // XGDRL_ENV_CAR_RACING_SIM_H_
