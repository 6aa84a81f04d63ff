// xgdrl-eval: evaluates a learner checkpoint on fixed seeds with the
// unmodified CarRacing reward and, optionally, scores the calibration of
// both success probabilities against Monte-Carlo rollouts
// (eval/evaluator.h). Exit 0 on success, 1 on an error, 2 on bad usage
// (RunToolMain: usage errors are INVALID_ARGUMENT).
#include <unistd.h>

#include <filesystem>
#include <iostream>
#include <string>

#include "common/flags.h"
#include "common/tool_main.h"
#include "eval/checkpoint_weights.h"
#include "eval/eval_output.h"
#include "eval/evaluator.h"
#include "nn/io/learner_checkpoint_file.h"
#include "transport/config_loader.h"

namespace {

using xgdrl::Status;

// A one-line bar redrawn in place on stderr (only when it is a terminal).
void DrawProgress(int done, int total) {
  constexpr int kWidth = 30;
  const int filled = total > 0 ? done * kWidth / total : kWidth;
  std::cerr << "\r[" << std::string(filled, '#')
            << std::string(kWidth - filled, ' ') << "] " << done << "/" << total
            << " episodes" << (done == total ? "\n" : "") << std::flush;
}

Status Main(int argc, char** argv) {
  xgdrl::FlagSet flags(
      "xgdrl-eval",
      "Evaluates a learner checkpoint: greedy (or epsilon-greedy) episodes "
      "on seeds seed-base + i with the unmodified CarRacing reward (no "
      "shaping, no early end), frame skip as trained; prints return mean / "
      "std / median, lap-finish rate and tile fraction; with "
      "--calibration-episodes, scores the learning- and introspection-based "
      "P against K Monte-Carlo rollouts per action (Brier, ECE, Pearson, "
      "Spearman). Files go to --out (see eval/eval_output.h). The run's "
      "configuration is the one the checkpoint records; --config FILE "
      "replaces it (needed for checkpoints that record none), --set "
      "overrides fields of either.");
  // No default --config: the checkpoint records its run's configuration.
  xgdrl::transport::ConfigFlags config_flags;
  xgdrl::transport::RegisterConfigFlags(&flags, &config_flags);
  std::string checkpoint, out_dir, fit_calibration, calibration_file;
  std::string reference_checkpoint;
  bool greedy_only = false;
  int64_t platt_below = 50;
  int64_t episodes = 100, seed_base = 1000000, workers = 1, max_frames = 1000;
  int64_t calib_episodes = 0, calib_interval = 50, rollouts = 8, horizon = 0;
  int64_t max_rollout_steps = 1000000;
  double epsilon = 0, calib_epsilon = 0.1;
  flags.AddString("checkpoint", &checkpoint,
                  "learner checkpoint (RUN_DIR/learner.ckpt); required");
  flags.AddString("out", &out_dir,
                  "output directory (default: the checkpoint's directory + "
                  "/eval)");
  flags.AddInt("episodes", &episodes, "evaluation episodes");
  flags.AddInt("seed-base", &seed_base, "episode i uses track seed base + i");
  flags.AddDouble("epsilon", &epsilon, "exploration rate (0: greedy)");
  flags.AddInt("workers", &workers,
               "threads, one env and network copy each (results do not "
               "depend on it)");
  flags.AddInt("max-frames", &max_frames,
               "env frames per episode, at most 1000 (the simulator's limit)");
  flags.AddInt("calibration-episodes", &calib_episodes,
               "score states of the first N episodes (0: no calibration)");
  flags.AddInt("calibration-interval", &calib_interval,
               "agent steps between scored states");
  flags.AddInt("rollouts", &rollouts, "Monte-Carlo rollouts per action (K)");
  flags.AddDouble("calibration-epsilon", &calib_epsilon,
                  "epsilon of the rollout policy (0 makes the K rollouts of "
                  "an action identical)");
  flags.AddInt("horizon", &horizon,
               "rollout cut in agent steps, counted as not finished (0: none)");
  flags.AddBool("calibration-greedy-only", &greedy_only,
                "score only the greedy action of each state (the agent's own "
                "choice): a twelfth of the rollouts");
  flags.AddString("fit-calibration", &fit_calibration,
                  "fit a monotone map per method (isotonic; Platt below "
                  "--platt-below pairs) from the raw estimate to the "
                  "Monte-Carlo frequency of these episodes' states and write "
                  "it to FILE (protobuf JSON, for xgdrl-explainer "
                  "--calibration); use seeds apart from the test seeds");
  flags.AddInt("platt-below", &platt_below,
               "fit Platt scaling instead of isotonic regression for methods "
               "with fewer pairs");
  flags.AddString("calibration", &calibration_file,
                  "score each method also after the maps in FILE (from "
                  "--fit-calibration on other seeds), as <method>_calibrated");
  flags.AddString("reference-checkpoint", &reference_checkpoint,
                  "score this checkpoint's success network too, on the same "
                  "states, as method success_reference (e.g. the checkpoint "
                  "xgdrl-fit-success refitted)");
  flags.AddInt("max-rollout-steps", &max_rollout_steps,
               "worst-case rollout agent steps per state; larger requests "
               "are refused");
  XG_RETURN_IF_ERROR(flags.Parse(argc, argv));
  if (flags.help_requested()) {
    std::cout << flags.Usage();
    return Status::Ok();
  }
  if (checkpoint.empty() || !flags.positional().empty()) {
    return xgdrl::InvalidArgumentError(
        "--checkpoint FILE is required and no positional arguments are "
        "taken (see --help)");
  }
  if (episodes < 1 || workers < 1 || max_frames < 1 || seed_base < 0 ||
      calib_episodes < 0 || calib_interval < 1 || rollouts < 1 || horizon < 0 ||
      max_rollout_steps < 1) {
    return xgdrl::InvalidArgumentError("counts must be positive (see --help)");
  }

  XG_ASSIGN_OR_RETURN(const xgdrl::proto::RunConfig config,
                      xgdrl::eval::ToolRunConfig(config_flags, checkpoint));
  XG_ASSIGN_OR_RETURN(const xgdrl::eval::CheckpointWeights weights,
                      xgdrl::eval::LoadCheckpointWeights(config, checkpoint));

  xgdrl::eval::EvalReport report;
  xgdrl::eval::EvalOptions& o = report.options;
  o.episodes = static_cast<int>(episodes);
  o.seed_base = static_cast<uint64_t>(seed_base);
  o.epsilon = epsilon;
  o.workers = static_cast<int>(workers);
  o.max_frames = static_cast<uint32_t>(max_frames);
  o.calibration_episodes = static_cast<int>(calib_episodes);
  o.calibration_interval = static_cast<int>(calib_interval);
  o.rollouts_per_action = static_cast<int>(rollouts);
  o.calibration_epsilon = calib_epsilon;
  o.horizon_steps = static_cast<int>(horizon);
  o.max_rollout_agent_steps = static_cast<uint64_t>(max_rollout_steps);
  o.calibration_greedy_only = greedy_only;
  if (!reference_checkpoint.empty()) {
    XG_ASSIGN_OR_RETURN(
        const xgdrl::nn::LearnerCheckpointFile ref,
        xgdrl::nn::ReadLearnerCheckpointFile(reference_checkpoint));
    if (!ref.success.has_value()) {
      return xgdrl::InvalidArgumentError("--reference-checkpoint " +
                                         reference_checkpoint +
                                         " has no success network");
    }
    o.reference_success_network =
        ref.success->online.weights().SerializeAsString();
  }
  xgdrl::explainer::CalibrationSet maps;
  if (!calibration_file.empty()) {
    XG_ASSIGN_OR_RETURN(
        maps, xgdrl::explainer::CalibrationSet::Load(calibration_file));
  }
  if ((!fit_calibration.empty() || !calibration_file.empty()) &&
      calib_episodes == 0) {
    return xgdrl::InvalidArgumentError(
        "--fit-calibration and --calibration need --calibration-episodes");
  }
  report.checkpoint = checkpoint;
  report.learner_step = weights.header.learner_step();
  report.q_networks = 1 + weights.weights.q_ensemble_size();

  const bool tty = isatty(STDERR_FILENO) == 1;
  XG_ASSIGN_OR_RETURN(
      report.result,
      xgdrl::eval::RunEvaluation(
          config, weights.weights, o,
          tty ? xgdrl::eval::ProgressFn(DrawProgress) : nullptr));
  const xgdrl::explainer::CalibrationSet* applied =
      maps.empty() ? nullptr : &maps;
  report.scores_all =
      xgdrl::eval::ScoreCalibration(report.result.calibration, false, applied);
  report.scores_greedy =
      xgdrl::eval::ScoreCalibration(report.result.calibration, true, applied);
  if (!fit_calibration.empty()) {
    xgdrl::proto::CalibrationFile file;
    file.set_checkpoint(checkpoint);
    file.set_learner_step(report.learner_step);
    file.set_seed_base(static_cast<uint64_t>(seed_base));
    file.set_episodes(static_cast<uint32_t>(calib_episodes));
    file.set_rollouts_per_action(static_cast<uint32_t>(rollouts));
    file.set_policy_epsilon(calib_epsilon);
    XG_RETURN_IF_ERROR(
        xgdrl::eval::FitCalibration(report.result.calibration, greedy_only,
                                    static_cast<int>(platt_below), &file));
    XG_RETURN_IF_ERROR(
        xgdrl::explainer::SaveCalibrationFile(fit_calibration, file));
    std::cout << "calibration maps (" << file.methods_size()
              << " methods) written to " << fit_calibration << "\n";
  }
  if (report.result.calibration.empty()) {
    report.scores_all.clear();
    report.scores_greedy.clear();
  }
  if (out_dir.empty()) {
    out_dir =
        (std::filesystem::path(checkpoint).parent_path() / "eval").string();
  }
  XG_RETURN_IF_ERROR(xgdrl::eval::WriteEvalFiles(out_dir, report));
  std::cout << xgdrl::eval::FormatEvalSummary(report) << "files in " << out_dir
            << "\n";
  return Status::Ok();
}

}  // namespace

int main(int argc, char** argv) {
  return xgdrl::RunToolMain("xgdrl-eval", [&] { return Main(argc, argv); });
}
