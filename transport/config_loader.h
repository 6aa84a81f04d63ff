// Loading the shared RunConfig (proto/config.proto): text-format files plus
// `path=value` overrides, and per-section validation.
//
//   ConfigFlags cf;
//   RegisterConfigFlags(&flags, &cf);      // --config FILE, --set a.b=v ...
//   XG_RETURN_IF_ERROR(flags.Parse(argc, argv));
//   XG_ASSIGN_OR_RETURN(proto::RunConfig config, LoadConfig(cf));
//   XG_RETURN_IF_ERROR(ValidateReplayConfig(config));
//
// Errors are InvalidArgument (NotFound for a missing file) and name the file,
// line and column, or the override. Thread-compatible.
#ifndef XGDRL_TRANSPORT_CONFIG_LOADER_H_
#define XGDRL_TRANSPORT_CONFIG_LOADER_H_

#include <string>
#include <vector>

#include "common/flags.h"
#include "common/state_spec.h"
#include "common/status.h"
#include "proto/config.pb.h"

namespace xgdrl::transport {

// Parses protobuf text format; `source` names the input in errors
// ("paper.textproto:12:7: Message type ... has no field named ...").
StatusOr<proto::RunConfig> ParseRunConfig(const std::string& text,
                                          const std::string& source);
StatusOr<proto::RunConfig> LoadRunConfigFile(const std::string& path);

// Applies "learner.batch_size=32" (dotted path of singular fields, value in
// text-format syntax: numbers, true/false, enum names, strings unquoted).
Status ApplyConfigOverride(const std::string& assignment,
                           proto::RunConfig* config);
Status ApplyConfigOverrides(const std::vector<std::string>& assignments,
                            proto::RunConfig* config);

struct ConfigFlags {
  std::string path;               // --config
  std::vector<std::string> sets;  // --set a.b=v c.d=w
};
void RegisterConfigFlags(FlagSet* flags, ConfigFlags* config_flags);
// Reads --config (required) and applies --set in order.
StatusOr<proto::RunConfig> LoadConfig(const ConfigFlags& config_flags);

// Range checks for the fields each role reads.
Status ValidateEnvConfig(const proto::RunConfig& config);
Status ValidateActorConfig(const proto::RunConfig& config);
Status ValidateReplayConfig(const proto::RunConfig& config);
Status ValidateLearnerConfig(const proto::RunConfig& config);
// All of the above.
Status ValidateRunConfig(const proto::RunConfig& config);

// The state shape of env.frame_stack, env.frame_size and env.num_actions:
// the one conversion every role uses. REQUIRES: ValidateEnvConfig(config)
// is ok (so the spec is valid).
StateSpec StateSpecOf(const proto::RunConfig& config);

}  // namespace xgdrl::transport

#endif  // XGDRL_TRANSPORT_CONFIG_LOADER_H_
