// Files and text the evaluator produces (read by orchestration/report/):
//   eval_episodes.csv     episode,seed,return,length,env_frames,lap_finished,
//                         off_playfield,tiles_visited,tiles_total,
//                         tile_fraction,missed_tiles (the unvisited tile
//                         indices, space-separated, ascending),
//                         action_counts (agent steps per action index,
//                         space-separated)
//   calibration_samples.csv  episode,step,action,greedy,q,goal_reward,
//                         p_learning,p_introspection_raw,
//                         p_introspection_rectified,
//                         p_introspection_normalized,introspection_defined,
//                         rollouts,rollouts_finished,p_monte_carlo,
//                         wilson_low,wilson_high   (p_learning empty: no P)
//   calibration_scores.csv   method,subset,n,brier,ece,pearson,spearman
//                         (subset "all" or "greedy"; empty: undefined)
//   reliability.csv       method,subset,bin_lower,bin_upper,count,
//                         mean_predicted,mean_observed
//   eval_summary.json     the checkpoint, its learner step and Q networks,
//                         the headline numbers (return, laps, the median
//                         env frames of the finished laps, the share of
//                         agent steps on a braking action) and the options
// Numbers are printed with 17 significant digits where they are results
// (files are compared bit-for-bit by the determinism tests). Blocking file
// I/O; thread-compatible.
#ifndef XGDRL_EVAL_EVAL_OUTPUT_H_
#define XGDRL_EVAL_EVAL_OUTPUT_H_

#include <string>
#include <vector>

#include "common/status.h"
#include "eval/evaluator.h"

namespace xgdrl::eval {

struct EvalReport {
  EvalOptions options;
  std::string checkpoint;
  uint64_t learner_step = 0;
  int q_networks = 1;  // > 1: the checkpoint's policy is a Q ensemble
  EvalResult result;
  std::vector<MethodScore> scores_all;     // ScoreCalibration(..., false)
  std::vector<MethodScore> scores_greedy;  // ScoreCalibration(..., true)
};

// Writes the five files into `dir` (created if missing).
Status WriteEvalFiles(const std::string& dir, const EvalReport& report);

// The human summary printed by xgdrl-eval.
std::string FormatEvalSummary(const EvalReport& report);

}  // namespace xgdrl::eval

#endif  // XGDRL_EVAL_EVAL_OUTPUT_H_
