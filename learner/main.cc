// xgdrl-learner: trains the Q- and P-networks from the replay until SIGINT,
// SIGTERM, a SHUTDOWN message or learner.max_updates; checkpoints and exits
// 0. See learner/learner.h for the loop and proto/wire.proto for sockets.
#include <iostream>
#include <memory>

#include "common/flags.h"
#include "common/tool_main.h"
#include "learner/learner.h"
#include "monitoring/resource_reporter.h"
#include "transport/config_loader.h"
#include "transport/control_auth.h"
#include "transport/role_command_line.h"
#include "transport/shutdown.h"

namespace xgdrl::learner {
namespace {

Status Main(int argc, char** argv) {
  FlagSet flags("xgdrl-learner",
                "Learner: samples the replay, trains Q and P, broadcasts "
                "weights, writes metrics CSVs and checkpoints.");
  transport::RoleCommandLine cli(
      &flags, {{"replay", transport::EndpointField::kReplay, "replay endpoint"},
               {"weights", transport::EndpointField::kWeights,
                "weights PUB endpoint to bind"},
               {"stats", transport::EndpointField::kLearnerStats,
                "stats ROUTER endpoint to bind"}});
  std::string run_dir, checkpoint, metrics_dir;
  std::string status_file;
  bool resume = false;
  double progress_period_s = 10;
  flags.AddString("run-dir", &run_dir,
                  "output directory: episodes.csv, losses.csv, resources.csv, "
                  "learner.ckpt (unless learner.metrics_dir / "
                  "learner.checkpoint_path say otherwise)");
  flags.AddString("checkpoint", &checkpoint,
                  "checkpoint file (default: learner.checkpoint_path, else "
                  "RUN_DIR/learner.ckpt)");
  flags.AddString("metrics-dir", &metrics_dir,
                  "CSV directory (default: learner.metrics_dir, else RUN_DIR)");
  flags.AddBool("resume", &resume,
                "continue from the checkpoint (step count, weights, Adam, "
                "counters); appends to the CSVs");
  flags.AddString("status-file", &status_file,
                  "write a machine-readable status here (common/status_file.h; "
                  "fields in learner/learner.h), with every progress line");
  flags.AddDouble("progress-period", &progress_period_s,
                  "seconds between progress lines on stdout");
  XG_ASSIGN_OR_RETURN(std::optional<proto::RunConfig> parsed,
                      cli.Parse(argc, argv));
  if (!parsed) return Status::Ok();  // --help
  const proto::RunConfig& config = *parsed;

  LearnerOptions options;
  options.metrics_dir = !metrics_dir.empty() ? metrics_dir
                        : !config.learner().metrics_dir().empty()
                            ? config.learner().metrics_dir()
                            : run_dir;
  options.checkpoint_path = !checkpoint.empty() ? checkpoint
                            : !config.learner().checkpoint_path().empty()
                                ? config.learner().checkpoint_path()
                            : !run_dir.empty() ? run_dir + "/learner.ckpt"
                                               : "";
  options.resume = resume;
  options.log = &std::cerr;
  options.progress = &std::cout;
  options.progress_period_s = progress_period_s;
  options.status_file = status_file;
  XG_ASSIGN_OR_RETURN(options.control_token,
                      transport::LoadControlToken(config.endpoints()));
  if (options.checkpoint_path.empty()) {
    std::cerr << "xgdrl-learner: no checkpoint path; nothing will be saved"
              << std::endl;
  }

  transport::InstallShutdownHandlers();
  transport::Context context;
  XG_RETURN_IF_ERROR(transport::ConfigureContext(config.endpoints(), &context));
  XG_ASSIGN_OR_RETURN(auto learner, Learner::Create(config, options, &context));
  // Tests and scripts read this line to learn the bound ports.
  std::cout << "xgdrl-learner: weights on " << learner->weights_endpoint()
            << ", stats on " << learner->stats_endpoint() << ", replay "
            << config.endpoints().replay() << ", step " << learner->step()
            << std::endl;
  // The cluster's resource ledger (kept by the explainer, if configured).
  XG_ASSIGN_OR_RETURN(std::unique_ptr<monitoring::ResourceReporter> reporter,
                      monitoring::StartClusterReporter(config, context, "learner"));
  const Status run =
      learner->Run([] { return transport::ShutdownRequested(); });
  std::cout << "xgdrl-learner: stopped at step " << learner->step()
            << ", weights v" << learner->weights_version() << ", "
            << learner->episodes() << " episodes, "
            << learner->updates_per_second() << " updates/s" << std::endl;
  return run;
}

}  // namespace
}  // namespace xgdrl::learner

int main(int argc, char** argv) {
  return xgdrl::RunToolMain("xgdrl-learner",
                            [&] { return xgdrl::learner::Main(argc, argv); });
}
