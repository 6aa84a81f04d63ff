// The command-line prologue every role's main shares: --config FILE and
// --set overrides (config_loader.h), one flag per endpoint the role may be
// given on the command line (an empty value leaves the config's),
// --insecure (endpoints.allow_insecure) and --help.
//
//   FlagSet flags("xgdrl-replay", "...");
//   RoleCommandLine cli(&flags, {{"endpoint", EndpointField::kReplay,
//                                 "address to bind"}});
//   flags.AddString("checkpoint", &checkpoint, "...");   // the role's own
//   XG_ASSIGN_OR_RETURN(std::optional<proto::RunConfig> config,
//                       cli.Parse(argc, argv));
//   if (!config) return Status::Ok();                     // --help shown
//
// Errors are the flag parser's and LoadConfig's (InvalidArgument, NotFound
// for a missing file). Not thread-safe; lives as long as the FlagSet.
#ifndef XGDRL_TRANSPORT_ROLE_COMMAND_LINE_H_
#define XGDRL_TRANSPORT_ROLE_COMMAND_LINE_H_

#include <optional>
#include <string>
#include <vector>

#include "common/flags.h"
#include "common/status.h"
#include "proto/config.pb.h"
#include "transport/config_loader.h"

namespace xgdrl::transport {

enum class EndpointField { kReplay, kWeights, kLearnerStats, kExplainer };

struct EndpointFlag {
  std::string name;  // without "--"
  EndpointField field;
  std::string help;  // " (default: endpoints.<field>)" is appended
};

class RoleCommandLine {
 public:
  // Registers the flags on `flags` (borrowed).
  RoleCommandLine(FlagSet* flags, std::vector<EndpointFlag> endpoints);
  RoleCommandLine(const RoleCommandLine&) = delete;
  RoleCommandLine& operator=(const RoleCommandLine&) = delete;

  // Parses argv. With --help, prints the usage to stdout and returns
  // nullopt; otherwise the loaded config with the endpoint flags applied.
  StatusOr<std::optional<proto::RunConfig>> Parse(int argc, char** argv);

 private:
  FlagSet* flags_;
  ConfigFlags config_flags_;
  std::vector<EndpointFlag> endpoints_;
  std::vector<std::string> values_;  // parallel to endpoints_
  bool insecure_ = false;
};

}  // namespace xgdrl::transport

#endif  // XGDRL_TRANSPORT_ROLE_COMMAND_LINE_H_
