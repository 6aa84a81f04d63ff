// xgdrl-replay: serves the replay table on a ROUTER socket until SIGINT,
// SIGTERM or a SHUTDOWN message; then checkpoints (if a path is configured),
// writes its final ReplayStats (--stats-file) and exits 0.
#include <google/protobuf/util/json_util.h>
#include <unistd.h>

#include <chrono>
#include <iostream>

#include "common/atomic_file.h"
#include "common/flags.h"
#include "common/status_file.h"
#include "common/tool_main.h"
#include "monitoring/resource_reporter.h"
#include "replay/replay_service.h"
#include "replay/table.h"
#include "transport/config_loader.h"
#include "transport/control_auth.h"
#include "transport/role_command_line.h"
#include "transport/shutdown.h"

namespace xgdrl::replay {
namespace {

Status Main(int argc, char** argv) {
  FlagSet flags("xgdrl-replay",
                "Replay server: actors insert transition chunks, the learner "
                "samples batches and updates priorities (proto/wire.proto).");
  transport::RoleCommandLine cli(
      &flags, {{"endpoint", transport::EndpointField::kReplay,
                "address to bind; tcp://127.0.0.1:* picks a free port"}});
  std::string checkpoint;
  std::string restore;
  std::string stats_file;
  std::string status_file;
  flags.AddString("checkpoint", &checkpoint,
                  "checkpoint file (default: replay.checkpoint_path)");
  flags.AddString("restore", &restore, "load this checkpoint before serving");
  flags.AddString(
      "status-file", &status_file,
      "write a machine-readable status here (common/status_file.h): "
      "state, pid and the bound endpoint "
      "(state running once it serves, stopped at the end)");
  flags.AddString("stats-file", &stats_file,
                  "at a clean stop, write the final ReplayStats here as JSON "
                  "(the supervisor's transition accounting reads it)");
  XG_ASSIGN_OR_RETURN(std::optional<proto::RunConfig> parsed,
                      cli.Parse(argc, argv));
  if (!parsed) return Status::Ok();  // --help
  proto::RunConfig& config = *parsed;
  if (!checkpoint.empty())
    config.mutable_replay()->set_checkpoint_path(checkpoint);
  XG_RETURN_IF_ERROR(transport::ValidateEnvConfig(config));
  XG_RETURN_IF_ERROR(transport::ValidateReplayConfig(config));
  if (config.endpoints().replay().empty()) {
    return InvalidArgumentError(
        "no endpoint: set --endpoint or endpoints.replay");
  }

  transport::InstallShutdownHandlers();
  Table table(TableOptions::FromConfig(config));
  if (!restore.empty()) {
    XG_RETURN_IF_ERROR(table.RestoreCheckpoint(restore));
    std::cout << "xgdrl-replay: restored " << table.size()
              << " transitions from " << restore << std::endl;
  }
  XG_ASSIGN_OR_RETURN(const std::string control_token,
                      transport::LoadControlToken(config.endpoints()));
  std::unique_ptr<ChunkLog> chunk_log;
  if (!config.replay().chunk_log_path().empty()) {
    // Chunks stored after the restored checkpoint (a crash lost them).
    uint64_t rejected = 0;
    ChunkLog::Recovered recovered;
    XG_ASSIGN_OR_RETURN(chunk_log,
                        ChunkLog::Open(
                            config.replay().chunk_log_path(),
                            [&](const proto::TransitionChunk& chunk) {
                              if (!table.ReinsertLoggedChunk(chunk).ok())
                                ++rejected;
                              return Status::Ok();
                            },
                            &recovered));
    std::cout << "xgdrl-replay: chunk log " << chunk_log->path() << ": "
              << recovered.chunks << " chunks re-inserted (" << rejected
              << " refused, " << recovered.torn_bytes
              << " torn bytes dropped); " << table.size() << " transitions"
              << std::endl;
  }
  transport::Context context;
  XG_RETURN_IF_ERROR(transport::ConfigureContext(config.endpoints(), &context));
  XG_ASSIGN_OR_RETURN(
      auto service,
      ReplayService::Create(config.replay(), config.endpoints().replay(),
                            &table, &context, &std::cerr, control_token));
  service->set_chunk_log(chunk_log.get());
  // Tests and scripts read this line to learn the bound port.
  std::cout << "xgdrl-replay: listening on " << service->endpoint()
            << std::endl;
  auto write_status = [&](const char* state) {
    return WriteServerStatus(status_file, state, service->endpoint(),
                             {{"size", std::to_string(table.size())}});
  };
  XG_RETURN_IF_ERROR(write_status("running"));
  // The cluster's resource ledger (kept by the explainer, if configured).
  XG_ASSIGN_OR_RETURN(
      std::unique_ptr<monitoring::ResourceReporter> reporter,
      monitoring::StartClusterReporter(config, context, "replay"));
  XG_RETURN_IF_ERROR(
      service->Run([] { return transport::ShutdownRequested(); }));
  if (transport::ShutdownRequested()) {
    // Stopped by a signal: store what the actors still send (ReplayService::
    // Drain); a cluster script that stopped them first sees no delay.
    XG_RETURN_IF_ERROR(service->Drain(std::chrono::milliseconds(300),
                                      std::chrono::seconds(5)));
  }
  const std::string& path = config.replay().checkpoint_path();
  if (!path.empty()) {
    XG_RETURN_IF_ERROR(table.SaveCheckpoint(path));
    if (chunk_log != nullptr) XG_RETURN_IF_ERROR(chunk_log->Truncate());
    std::cout << "xgdrl-replay: checkpoint of " << table.size()
              << " transitions written to " << path << std::endl;
  }
  const proto::ReplayStats stats = table.Stats();
  std::cout << "xgdrl-replay: stopped; size " << stats.size() << ", inserts "
            << stats.inserts() << ", samples " << stats.samples()
            << ", bytes/transition " << stats.bytes_per_transition()
            << std::endl;
  if (!stats_file.empty()) {
    std::string json;
    google::protobuf::util::JsonPrintOptions options;
    options.preserve_proto_field_names = true;
    options.always_print_primitive_fields = true;
    if (!google::protobuf::util::MessageToJsonString(stats, &json, options)
             .ok()) {
      return InternalError("cannot encode the replay stats as JSON");
    }
    XG_RETURN_IF_ERROR(WriteFileAtomically(stats_file, json + "\n"));
  }
  return write_status("stopped");
}

}  // namespace
}  // namespace xgdrl::replay

int main(int argc, char** argv) {
  return xgdrl::RunToolMain("xgdrl-replay",
                            [&] { return xgdrl::replay::Main(argc, argv); });
}
