#include "transport/role_command_line.h"

#include <iostream>

namespace xgdrl::transport {
namespace {

const char* FieldName(EndpointField field) {
  switch (field) {
    case EndpointField::kReplay:
      return "replay";
    case EndpointField::kWeights:
      return "weights";
    case EndpointField::kLearnerStats:
      return "learner_stats";
    case EndpointField::kExplainer:
      return "explainer";
  }
  return "?";
}

void Set(EndpointField field, const std::string& value, proto::Endpoints* e) {
  switch (field) {
    case EndpointField::kReplay:
      e->set_replay(value);
      break;
    case EndpointField::kWeights:
      e->set_weights(value);
      break;
    case EndpointField::kLearnerStats:
      e->set_learner_stats(value);
      break;
    case EndpointField::kExplainer:
      e->set_explainer(value);
      break;
  }
}

}  // namespace

RoleCommandLine::RoleCommandLine(FlagSet* flags,
                                 std::vector<EndpointFlag> endpoints)
    : flags_(flags),
      endpoints_(std::move(endpoints)),
      values_(endpoints_.size()) {  // sized once: the flags point into it
  RegisterConfigFlags(flags_, &config_flags_);
  for (size_t i = 0; i < endpoints_.size(); ++i) {
    const EndpointFlag& e = endpoints_[i];
    flags_->AddString(
        e.name, &values_[i],
        e.help + " (default: endpoints." + FieldName(e.field) + ")");
  }
  flags_->AddBool("insecure", &insecure_,
                  "allow binding beyond loopback without CURVE "
                  "(endpoints.allow_insecure)");
}

StatusOr<std::optional<proto::RunConfig>> RoleCommandLine::Parse(int argc,
                                                                 char** argv) {
  XG_RETURN_IF_ERROR(flags_->Parse(argc, argv));
  if (flags_->help_requested()) {
    std::cout << flags_->Usage();
    return std::optional<proto::RunConfig>();
  }
  XG_ASSIGN_OR_RETURN(proto::RunConfig config, LoadConfig(config_flags_));
  for (size_t i = 0; i < endpoints_.size(); ++i) {
    if (!values_[i].empty()) {
      Set(endpoints_[i].field, values_[i], config.mutable_endpoints());
    }
  }
  if (insecure_) config.mutable_endpoints()->set_allow_insecure(true);
  return std::optional<proto::RunConfig>(std::move(config));
}

}  // namespace xgdrl::transport
