// The logic of the xgdrl-env tool (env/tools/xgdrl_env_main.cc is a thin
// main): CarRacing rollouts to CSV / PNG frames / MP4, and a throughput
// benchmark.
//
//   xgdrl-env rollout --seed 0 --episodes 2 --policy random --csv out.csv
//   xgdrl-env bench --seconds 5 --frame-skip 3
//
// Blocking, single-threaded; writes only the files named by flags.
#ifndef XGDRL_ENV_TOOLS_ENV_CLI_H_
#define XGDRL_ENV_TOOLS_ENV_CLI_H_

#include <cstdint>
#include <ostream>
#include <string>
#include <vector>

#include "common/status.h"
#include "env/action.h"

namespace xgdrl::env {

struct RolloutOptions {
  uint64_t seed = 0;  // episode e plays the track of seed + e
  int episodes = 1;
  int max_steps = 1000;  // per episode; the env truncates at 1000 anyway
  bool random_policy = false;
  Action action;                // the constant action when !random_policy
  std::string track_file;       // play this track in every episode
  std::string save_track_file;  // write the first episode's track here
  std::string csv_file;         // one row per step
  std::string frames_dir;       // 96x96 state PNGs, ep<E>_step<S>.png
  std::string video_file;       // 600x400 human view, all episodes, 50 fps
  bool render = true;           // state image every step
};

struct EpisodeSummary {
  uint64_t seed = 0;  // track seed (the file's, if any, else seed + e)
  int steps = 0;
  double episode_return = 0;
  int tiles_visited = 0;
  int tiles_total = 0;
  bool terminated = false;
  bool truncated = false;
  bool lap_finished = false;
};

// Runs the episodes, writing the requested files; prints one line per
// episode to out. Errors: bad options, unreadable track, unwritable files.
StatusOr<std::vector<EpisodeSummary>> RunRollout(const RolloutOptions& options,
                                                 std::ostream& out);

struct BenchOptions {
  double seconds = 3;  // per mode, split over `repeats` runs
  int repeats = 5;
  int frame_skip = 3;  // actions repeated, only the last step rendered
  uint64_t seed = 0;
  // State canvas backends to time the rendered modes on, each in turn.
  std::vector<std::string> backends = {"osmesa", "cpu"};
};

// Prints median steps/s of: physics only; ms per Restore of a 500-step
// snapshot (a sim one step past it); then, per state backend, physics +
// state image each step and frame skip (env steps/s and agent steps/s). Random
// actions, resets included. Pin to one core (taskset -c 0) for comparable
// figures.
Status RunBench(const BenchOptions& options, std::ostream& out);

// The whole command line ("xgdrl-env <command> [flags]"); returns the exit
// code (0 ok, 1 runtime error, 2 usage error).
int EnvCliMain(int argc, char** argv, std::ostream& out, std::ostream& err);

}  // namespace xgdrl::env

#endif  // XGDRL_ENV_TOOLS_ENV_CLI_H_
