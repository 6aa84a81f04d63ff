// The evaluator: how well a trained agent drives, and how well its two
// success probabilities match Monte-Carlo estimates of the truth.
//
// Episodes. Episode i (0-based) runs on the track of reset seed
// seed_base + i with the unmodified CarRacing reward: EvalEnvConfig() keeps
// the training run's frame skip, frame stack and action set but uses the
// GYMNASIUM protocol (no reward shaping, no early end) and a 1000-frame
// limit. Actions are epsilon-greedy on Q, drawn as the explainer's
// rollouts draw them: every agent step takes u = (rng() >> 11) * 2^-53 from
// std::mt19937_64(DeriveSeed(seed_base, {kEpisodeStream, i})) and, if
// u < epsilon, the action rng() % num_actions, else argmax Q (the first
// maximum).
//
// Calibration (calibration_episodes > 0). In each of the first
// calibration_episodes episodes, the states at agent steps interval,
// 2 * interval, ... (while the episode lasts) are restored from their
// action log (explainer::RestoredEpisode) and scored: per action Q, the
// learning-based P (P-network output) and the introspection-based P
// (explainer::BuildExplanation: raw, rectified, and min-max normalised over
// a causal rolling window of the last `normalization_window` calibration
// states in (episode, step) order, as the explainer serves it; R_T is the
// config's explainer.fixed_goal_reward if > 0, else the episode's running
// return, here the unshaped one), against explainer::RunGroundTruth with K
// rollouts per action under epsilon-greedy with calibration_epsilon and
// seed DeriveSeed(seed_base, {kGroundTruthStream, i, step}). With
// calibration_epsilon 0 the K rollouts of one action coincide (the env is
// deterministic), so P_MC is 0 or 1.
//
// Workers. `workers` threads take episodes from a shared counter; each owns
// one env (renderer), one policy copy. Every random stream depends only on
// (seed_base, episode, step), so the results do not depend on `workers`.
//
// RunEvaluation blocks until done; the progress callback is called from
// worker threads (serialised by a mutex) after each finished episode.
#ifndef XGDRL_EVAL_EVALUATOR_H_
#define XGDRL_EVAL_EVALUATOR_H_

#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "common/status.h"
#include "env/car_racing_env.h"
#include "eval/metrics.h"
#include "explainer/calibration.h"
#include "proto/config.pb.h"
#include "proto/wire.pb.h"

namespace xgdrl::eval {

inline constexpr uint64_t kEpisodeStream = 0xE7A1;
inline constexpr uint64_t kGroundTruthStream = 0x6A7D;
inline constexpr char kMethodSuccessTimeFixed[] = "success_time_fixed";
inline constexpr char kMethodSuccessReference[] = "success_reference";

struct EvalOptions {
  int episodes = 100;
  uint64_t seed_base = 1000000;  // away from training's derived seeds
  double epsilon = 0;            // evaluation policy; 0 = greedy
  int workers = 1;
  uint32_t max_frames = 1000;  // env frames per episode
  // Calibration.
  int calibration_episodes = 0;   // 0: off
  int calibration_interval = 50;  // agent steps between scored states
  int rollouts_per_action = 8;    // K
  double calibration_epsilon = 0.1;
  int horizon_steps = 0;  // 0: rollouts run until the episode ends
  uint64_t max_rollout_agent_steps = 1000000;  // per state (RunGroundTruth)
  // Score only the greedy action of each state (the agent's action), not
  // every action: a twelfth of the rollouts.
  bool calibration_greedy_only = false;
  // A serialized proto::NnWeights of another success network for the same
  // states (for example the TD-trained one a refit replaced,
  // xgdrl-fit-success), scored beside the policy's as method
  // "success_reference" with the same side inputs; empty: none.
  std::string reference_success_network;
};

struct EpisodeResult {
  int episode = 0;
  uint64_t seed = 0;
  double episode_return = 0;  // unshaped CarRacing return
  int length = 0;             // agent steps
  int env_frames = 0;
  bool lap_finished = false;
  bool off_playfield = false;  // terminal without a finished lap
  int tiles_visited = 0;
  int tiles_total = 0;
  // Indices of the tiles never visited, ascending (tile 0 starts the lap):
  // where an unfinished lap lost its tiles.
  std::vector<int> missed_tiles;
  // Agent steps taken with each discrete action, by index (how often the
  // policy brakes, coasts, steers).
  std::vector<int> action_counts;
  int braking_steps = 0;  // agent steps on a braking action of the set
  double tile_fraction() const {
    return tiles_total > 0 ? double(tiles_visited) / tiles_total : 0.0;
  }
};

// One (state, action) pair of the calibration set.
struct CalibrationSample {
  int episode = 0;
  int step = 0;  // agent steps replayed before the state
  int action = 0;
  bool greedy = false;  // action == argmax Q of the state
  double q = 0;
  double running_return = 0;         // R_T used
  std::optional<double> p_learning;  // absent without a P-network
  // The success network at this state's time left; absent without one.
  std::optional<double> p_success;
  // The same network with its time input held at 1 (the episode's start):
  // what it predicts without knowing the time (method "success_time_fixed",
  // a diagnostic of the time input, never calibrated or served).
  std::optional<double> p_success_time_fixed;
  // EvalOptions.reference_success_network's output; absent without one.
  std::optional<double> p_success_reference;
  // Tiles the state had left behind unvisited (env::TilesLeftBehind).
  int tiles_left_behind = 0;
  // The part of the lap still to drive (env::LapLeftFraction).
  double lap_left = 0;
  double p_introspection_raw = 0;
  double p_introspection_rectified = 0;
  double p_introspection_normalized = 0;
  bool introspection_defined = false;
  int rollouts = 0;
  int rollouts_finished = 0;
  double wilson_low = 0;
  double wilson_high = 1;
  double p_monte_carlo() const {
    return rollouts > 0 ? double(rollouts_finished) / rollouts : 0.0;
  }
};

struct MethodScore {
  std::string method;  // "learning", "introspection_normalized", ...
  int n = 0;
  double brier = 0;
  double ece = 0;  // 10 bins
  std::optional<double> pearson;
  std::optional<double> spearman;
  std::vector<ReliabilityBin> reliability;
};

struct EvalResult {
  std::vector<EpisodeResult> episodes;         // by episode index
  std::vector<CalibrationSample> calibration;  // by (episode, step, action)
  uint64_t rollout_agent_steps = 0;
  double wall_time_s = 0;
};

// The evaluation env section derived from the training run's (see above).
proto::EnvConfig EvalEnvConfig(const proto::EnvConfig& training,
                               uint32_t max_frames);

using ProgressFn = std::function<void(int episodes_done, int episodes_total)>;

// Called at every agent step of every episode, before the action is applied:
// the episode index, the agent steps taken so far, the action about to be
// taken and the env in the state the policy saw (its frames() are the
// network's input, its sim() the lap's progress). Called from worker
// threads, one episode on one thread: writing to per-episode storage needs
// no lock.
using StepObserver = std::function<void(int episode, int step, int action,
                                        const env::CarRacingEnv& env)>;

// InvalidArgument for bad options, weights the policy refuses or a
// reference network that does not take the policy's states; env and
// ground-truth errors pass through (the first one, with the episode).
StatusOr<EvalResult> RunEvaluation(const proto::RunConfig& config,
                                   const proto::WeightsUpdate& weights,
                                   const EvalOptions& options,
                                   const ProgressFn& progress = nullptr,
                                   const StepObserver& observer = nullptr);

// Scores over all calibration pairs (or greedy ones only) for the methods
// "success" and "learning" (when those networks are present),
// "introspection_rectified" and "introspection_normalized", against
// p_monte_carlo(). With calibration maps (not null), each method that has
// one is also scored after the map, as "<method>_calibrated".
std::vector<MethodScore> ScoreCalibration(
    const std::vector<CalibrationSample>& samples, bool greedy_only,
    const explainer::CalibrationSet* calibration = nullptr);

// The raw estimates of each method over the samples (greedy ones only if
// asked), with their Monte-Carlo targets: method -> (x, y).
std::vector<
    std::pair<std::string, std::pair<std::vector<double>, std::vector<double>>>>
MethodPairs(const std::vector<CalibrationSample>& samples, bool greedy_only);

// Fits a map per method on the samples (isotonic; Platt scaling below
// platt_below pairs) and fills the file's methods and pair counts.
Status FitCalibration(const std::vector<CalibrationSample>& samples,
                      bool greedy_only, int platt_below,
                      proto::CalibrationFile* file);

}  // namespace xgdrl::eval

#endif  // XGDRL_EVAL_EVALUATOR_H_
