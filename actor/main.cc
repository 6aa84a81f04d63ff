// xgdrl-actor: steps CarRacing with the learner's newest Q-network and
// streams transitions to the replay until actor.max_episodes, SIGINT or
// SIGTERM; then drains its acks, logs what was not acknowledged and exits 0.
#include <iostream>

#include "actor/actor.h"
#include "common/flags.h"
#include "common/tool_main.h"
#include "transport/role_command_line.h"
#include "transport/shutdown.h"

namespace xgdrl::actor {
namespace {

Status Main(int argc, char** argv) {
  FlagSet flags("xgdrl-actor",
                "Actor: runs the simulator epsilon-greedily with the "
                "learner's Q-network, streams transitions to the replay, "
                "reports episode stats to the learner (proto/wire.proto).");
  transport::RoleCommandLine cli(
      &flags, {{"replay", transport::EndpointField::kReplay, "replay address"},
               {"weights", transport::EndpointField::kWeights,
                "learner weights PUB address"},
               {"learner-stats", transport::EndpointField::kLearnerStats,
                "learner stats address"}});
  int64_t actor_id = 0;
  int64_t incarnation = 0;
  int64_t max_episodes = -1;
  std::string counters_file;
  flags.AddInt("actor-id", &actor_id, "this actor's id (seeds derive from it)");
  flags.AddInt("incarnation", &incarnation,
               "restart count of this actor id; a new value starts a fresh "
               "replay stream");
  flags.AddInt("max-episodes", &max_episodes,
               "episodes to run (default: actor.max_episodes; 0: no limit)");
  flags.AddString("counters-file", &counters_file,
                  "keep this incarnation's transition counts in this file, "
                  "current on every step (accounting/actor_counters.h; the "
                  "supervisor's accounting reads it, also after a kill)");
  XG_ASSIGN_OR_RETURN(std::optional<proto::RunConfig> parsed,
                      cli.Parse(argc, argv));
  if (!parsed) return Status::Ok();  // --help
  proto::RunConfig& config = *parsed;
  if (actor_id < 0 || actor_id > UINT32_MAX || incarnation < 0) {
    return InvalidArgumentError("--actor-id and --incarnation must be >= 0");
  }
  if (max_episodes >= 0) {
    config.mutable_actor()->set_max_episodes(
        static_cast<uint32_t>(max_episodes));
  }

  transport::InstallShutdownHandlers();
  transport::Context context;
  XG_RETURN_IF_ERROR(transport::ConfigureContext(config.endpoints(), &context));
  ActorOptions options;
  options.actor_id = static_cast<uint32_t>(actor_id);
  options.incarnation = static_cast<uint64_t>(incarnation);
  options.log = &std::cout;
  options.counters_path = counters_file;
  XG_ASSIGN_OR_RETURN(std::unique_ptr<Actor> actor,
                      Actor::Create(config, options, &context));
  return actor->Run([] { return transport::ShutdownRequested(); });
}

}  // namespace
}  // namespace xgdrl::actor

int main(int argc, char** argv) {
  return xgdrl::RunToolMain("xgdrl-actor",
                            [&] { return xgdrl::actor::Main(argc, argv); });
}
