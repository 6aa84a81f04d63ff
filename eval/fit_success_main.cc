// xgdrl-fit-success: refits a learner checkpoint's success network on the
// outcomes of the explained policy's own episodes and writes a new
// checkpoint (eval/success_fit.h). Exit 0 on success, 1 on an error, 2 on
// bad usage (RunToolMain: usage errors are INVALID_ARGUMENT).
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <iostream>
#include <string>

#include "common/flags.h"
#include "common/tool_main.h"
#include "eval/checkpoint_weights.h"
#include "eval/success_fit.h"
#include "transport/config_loader.h"

namespace {

using xgdrl::Status;

void PrintReport(const xgdrl::eval::SuccessFitReport& r,
                 const xgdrl::eval::SuccessFitOptions& o) {
  std::printf(
      "episodes %d (seeds %llu..%llu, epsilon %g): %d laps; examples: %d "
      "train (label mean %.3f), %d held out (%.3f); collect %.0f s, train "
      "%.0f s\n",
      r.episodes, static_cast<unsigned long long>(o.seed_base),
      static_cast<unsigned long long>(o.seed_base + o.episodes - 1),
      o.policy_epsilon, r.laps, r.train_examples, r.train_label_mean,
      r.holdout_examples, r.holdout_label_mean, r.collect_wall_s,
      r.train_wall_s);
  std::printf(
      "training: stride %d, %d epochs, minibatch %d, learning rate %g, "
      "holdout fraction %g, shuffle seed %llu, %u frames per episode\n",
      o.stride, o.epochs, o.minibatch, o.learning_rate, o.holdout_fraction,
      static_cast<unsigned long long>(o.seed), o.max_frames);
  std::printf("epoch  train_bce  holdout_bce  holdout_brier\n");
  for (const xgdrl::eval::EpochScore& e : r.epochs) {
    std::printf("%5d  %9.4f  %11.4f  %13.4f%s\n", e.epoch, e.train_loss,
                e.holdout_bce, e.holdout_brier,
                e.epoch == r.epoch_kept ? "  kept" : "");
  }
}

Status Main(int argc, char** argv) {
  xgdrl::FlagSet flags(
      "xgdrl-fit-success",
      "Refits the success network of a learner checkpoint on Monte-Carlo "
      "labels: plays --episodes episodes of the explained policy "
      "(epsilon-greedy on the checkpoint's Q at --epsilon, seeds seed-base + "
      "i, unshaped, 1000 frames), labels every --stride-th state with whether "
      "its episode finished the lap, trains the network on them (BCE, Adam) "
      "and keeps the epoch with the lowest BCE on the held-out episodes. "
      "Writes --out, a copy of the checkpoint with the refitted network. Use "
      "seeds apart from the calibration and test seeds. Memory: about 1.8 "
      "MB per episode at stride 5 (4 x 96 x 96 states).");
  xgdrl::transport::ConfigFlags config_flags;
  xgdrl::transport::RegisterConfigFlags(&flags, &config_flags);
  std::string checkpoint, out;
  xgdrl::eval::SuccessFitOptions o;
  int64_t episodes = o.episodes, seed_base = static_cast<int64_t>(o.seed_base),
          workers = o.workers, stride = o.stride, epochs = o.epochs,
          minibatch = o.minibatch, max_frames = o.max_frames,
          seed = static_cast<int64_t>(o.seed);
  flags.AddString("checkpoint", &checkpoint, "learner checkpoint; required");
  flags.AddString("out", &out, "checkpoint to write; required");
  flags.AddInt("episodes", &episodes, "episodes to play");
  flags.AddInt("seed-base", &seed_base, "episode i uses track seed base + i");
  flags.AddDouble("epsilon", &o.policy_epsilon,
                  "epsilon of the explained policy");
  flags.AddInt("workers", &workers, "episode threads");
  flags.AddInt("max-frames", &max_frames, "env frames per episode");
  flags.AddInt("stride", &stride, "record a state every N agent steps");
  flags.AddInt("epochs", &epochs, "passes over the training examples");
  flags.AddInt("minibatch", &minibatch, "examples per Adam step");
  flags.AddDouble("learning-rate", &o.learning_rate, "Adam learning rate");
  flags.AddDouble("holdout-fraction", &o.holdout_fraction,
                  "the last episodes held out to choose the epoch");
  flags.AddInt("seed", &seed, "seed of the shuffle");
  XG_RETURN_IF_ERROR(flags.Parse(argc, argv));
  if (flags.help_requested()) {
    std::cout << flags.Usage();
    return Status::Ok();
  }
  if (checkpoint.empty() || out.empty() || !flags.positional().empty()) {
    return xgdrl::InvalidArgumentError(
        "--checkpoint FILE and --out FILE are required and no positional "
        "arguments are taken (see --help)");
  }
  constexpr int64_t kMaxCount = 1000000;
  for (const int64_t v : {episodes, workers, stride, minibatch, max_frames}) {
    if (v < 1 || v > kMaxCount) {
      return xgdrl::InvalidArgumentError(
          "--episodes, --workers, --stride, --minibatch and --max-frames "
          "must be in [1, 1000000] (see --help)");
    }
  }
  if (epochs < 0 || epochs > kMaxCount || seed_base < 0 || seed < 0) {
    return xgdrl::InvalidArgumentError(
        "--epochs must be in [0, 1000000], --seed-base and --seed >= 0");
  }
  // Checked before the episodes: a typo would throw their work away.
  const std::filesystem::path out_dir =
      std::filesystem::absolute(out).parent_path();
  if (!std::filesystem::is_directory(out_dir) ||
      access(out_dir.c_str(), W_OK) != 0) {
    return xgdrl::InvalidArgumentError("--out " + out +
                                       ": its directory is not writable");
  }
  o.episodes = static_cast<int>(episodes);
  o.seed_base = static_cast<uint64_t>(seed_base);
  o.workers = static_cast<int>(workers);
  o.stride = static_cast<int>(stride);
  o.epochs = static_cast<int>(epochs);
  o.minibatch = static_cast<int>(minibatch);
  o.max_frames = static_cast<uint32_t>(max_frames);
  o.seed = static_cast<uint64_t>(seed);
  XG_ASSIGN_OR_RETURN(const xgdrl::proto::RunConfig config,
                      xgdrl::eval::ToolRunConfig(config_flags, checkpoint));
  XG_ASSIGN_OR_RETURN(
      const xgdrl::eval::SuccessFitReport report,
      xgdrl::eval::RefitSuccessCheckpoint(config, checkpoint, out, o));
  PrintReport(report, o);
  std::cout << "written " << out << "\n";
  return Status::Ok();
}

}  // namespace

int main(int argc, char** argv) {
  return xgdrl::RunToolMain("xgdrl-fit-success",
                            [&] { return Main(argc, argv); });
}
