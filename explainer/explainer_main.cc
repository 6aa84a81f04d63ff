// xgdrl-explainer: the explainer service. Binds endpoints.explainer,
// subscribes to the learner's weights, writes <run-dir>/resources.csv and
// reports its own resources like every process; serves until SIGINT or
// SIGTERM. Prints "xgdrl-explainer: listening on <endpoint>" once bound.
#include <unistd.h>

#include <iostream>

#include "common/flags.h"
#include "common/status_file.h"
#include "common/tool_main.h"
#include "explainer/explainer_service.h"
#include "monitoring/resource_reporter.h"
#include "nn/io/weights_file.h"
#include "transport/config_loader.h"
#include "transport/role_command_line.h"
#include "transport/shutdown.h"

namespace xgdrl::explainer {
namespace {

// A weights file (nn/io/weights_file.h) as a WeightsUpdate field.
StatusOr<std::string> ReadWeightsPayload(const std::string& path,
                                         uint64_t* version) {
  XG_ASSIGN_OR_RETURN(std::string payload,
                      nn::ReadFramedFile(path, nn::PayloadKind::kWeights));
  proto::NnWeights weights;
  if (!weights.ParseFromString(payload)) {
    return DataLossError(path + ": not an NnWeights payload");
  }
  *version = std::max<uint64_t>(*version, weights.version());
  return payload;
}

Status Main(int argc, char** argv) {
  FlagSet flags("xgdrl-explainer",
                "Explainer service: why / why-not answers with both success "
                "probabilities, Monte-Carlo ground truth and the resource "
                "ledger (proto/explain.proto).");
  transport::RoleCommandLine cli(
      &flags, {{"endpoint", transport::EndpointField::kExplainer,
                "address to bind; tcp://127.0.0.1:* picks a free port"},
               {"weights", transport::EndpointField::kWeights,
                "learner weights PUB to subscribe; 'none' disables"}});
  std::string run_dir, q_file, p_file, calibration;
  std::string status_file;
  double report_period_s = 0;
  flags.AddString("run-dir", &run_dir,
                  "directory for resources.csv (default: explainer.run_dir)");
  flags.AddString("q-weights", &q_file,
                  "start with this Q-network weights file (nn/io format); "
                  "newer learner broadcasts replace it");
  flags.AddString("p-weights", &p_file,
                  "P-network weights file (with "
                  "--q-weights)");
  flags.AddString("calibration", &calibration,
                  "calibration maps (xgdrl-eval --fit-calibration): serve "
                  "calibrated values with their 95% interval beside the raw "
                  "ones");
  flags.AddString(
      "status-file", &status_file,
      "write a machine-readable status here (common/status_file.h): "
      "state, pid and the bound endpoint "
      "(state running once it serves, stopped at the end)");
  flags.AddDouble("report-period", &report_period_s,
                  "seconds between the explainer's own resource reports "
                  "(default: explainer.resource_report_period_s or 10)");
  XG_ASSIGN_OR_RETURN(std::optional<proto::RunConfig> parsed,
                      cli.Parse(argc, argv));
  if (!parsed) return Status::Ok();  // --help
  const proto::RunConfig& config = *parsed;
  XG_RETURN_IF_ERROR(transport::ValidateEnvConfig(config));
  ExplainerOptions options;
  options.config = config;
  options.endpoint = config.endpoints().explainer();
  if (options.endpoint.empty()) options.endpoint = "tcp://127.0.0.1:5553";
  options.weights_endpoint = config.endpoints().weights();
  if (options.weights_endpoint == "none") options.weights_endpoint.clear();
  options.run_dir = run_dir.empty() ? config.explainer().run_dir() : run_dir;
  options.calibration_path = calibration;
  options.log = &std::cerr;
  if (report_period_s <= 0) {
    report_period_s = config.explainer().resource_report_period_s() > 0
                          ? config.explainer().resource_report_period_s()
                          : 10;
  }

  transport::InstallShutdownHandlers();
  transport::Context context;
  XG_RETURN_IF_ERROR(transport::ConfigureContext(config.endpoints(), &context));
  XG_ASSIGN_OR_RETURN(std::unique_ptr<ExplainerService> service,
                      ExplainerService::Create(options, &context));
  if (!q_file.empty()) {
    proto::WeightsUpdate update;
    uint64_t version = 1;
    XG_ASSIGN_OR_RETURN(*update.mutable_network(),
                        ReadWeightsPayload(q_file, &version));
    if (!p_file.empty()) {
      XG_ASSIGN_OR_RETURN(*update.mutable_p_network(),
                          ReadWeightsPayload(p_file, &version));
    }
    update.set_version(version);
    XG_RETURN_IF_ERROR(service->InstallWeights(update));
  } else if (!p_file.empty()) {
    return InvalidArgumentError("--p-weights needs --q-weights");
  }
  // Tests and scripts read this line to learn the bound port.
  std::cout << "xgdrl-explainer: listening on " << service->endpoint()
            << std::endl;
  XG_RETURN_IF_ERROR(
      WriteServerStatus(status_file, "running", service->endpoint()));
  // The explainer is in its own ledger like every other process.
  monitoring::ResourceReporterOptions reporter_options;
  reporter_options.endpoint = service->endpoint();
  reporter_options.role = "explainer";
  reporter_options.period_s = report_period_s;
  if (context.curve() != nullptr) reporter_options.curve = *context.curve();
  XG_ASSIGN_OR_RETURN(std::unique_ptr<monitoring::ResourceReporter> reporter,
                      monitoring::ResourceReporter::Create(reporter_options));
  reporter->Start();
  XG_RETURN_IF_ERROR(
      service->Run([] { return transport::ShutdownRequested(); }));
  std::cout << "xgdrl-explainer: stopped" << std::endl;
  return WriteServerStatus(status_file, "stopped", service->endpoint());
}

}  // namespace
}  // namespace xgdrl::explainer

int main(int argc, char** argv) {
  return xgdrl::RunToolMain("xgdrl-explainer",
                            [&] { return xgdrl::explainer::Main(argc, argv); });
}
