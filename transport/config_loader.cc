#include "transport/config_loader.h"

#include <google/protobuf/descriptor.h>
#include <google/protobuf/io/tokenizer.h>
#include <google/protobuf/text_format.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <memory>
#include <sstream>

namespace xgdrl::transport {
namespace {

namespace pb = google::protobuf;

// Collects the first parse error with a 1-based line and column.
class FirstErrorCollector : public pb::io::ErrorCollector {
 public:
  void AddError(int line, pb::io::ColumnNumber column,
                const std::string& message) override {
    if (!error_.empty()) return;
    if (line < 0) {
      error_ = message;
    } else {
      error_ = std::to_string(line + 1) + ":" + std::to_string(column + 1) +
               ": " + message;
    }
  }
  const std::string& error() const { return error_; }

 private:
  std::string error_;
};

Status Require(bool ok, const std::string& what) {
  return ok ? Status::Ok() : InvalidArgumentError("config: " + what);
}

// A repeated scalar's override replaces the whole list: "a,b,c" or
// "[a,b,c]" (empty: no values).
Status ReplaceRepeatedScalar(const std::string& assignment,
                             const pb::FieldDescriptor* field, std::string list,
                             pb::Message* message) {
  if (list.size() >= 2 && list.front() == '[' && list.back() == ']') {
    list = list.substr(1, list.size() - 2);
  }
  if (list.find_first_of("{}[]:\n") != std::string::npos) {
    return InvalidArgumentError("override '" + assignment +
                                "': a list of values is a,b,c");
  }
  std::unique_ptr<pb::Message> parsed(message->New());
  FirstErrorCollector errors;
  pb::TextFormat::Parser parser;
  parser.RecordErrorsTo(&errors);
  if (!parser.ParseFromString(field->name() + ": [" + list + "]",
                              parsed.get())) {
    return InvalidArgumentError(
        "override '" + assignment + "': bad values for " + field->full_name() +
        (errors.error().empty() ? std::string() : " (" + errors.error() + ")"));
  }
  message->GetReflection()->ClearField(message, field);
  message->MergeFrom(*parsed);
  return Status::Ok();
}

}  // namespace

StatusOr<proto::RunConfig> ParseRunConfig(const std::string& text,
                                          const std::string& source) {
  proto::RunConfig config;
  FirstErrorCollector errors;
  pb::TextFormat::Parser parser;
  parser.RecordErrorsTo(&errors);
  if (!parser.ParseFromString(text, &config)) {
    return InvalidArgumentError(source + ":" + errors.error());
  }
  return config;
}

StatusOr<proto::RunConfig> LoadRunConfigFile(const std::string& path) {
  std::ifstream in(path);
  if (!in) return NotFoundError("cannot open config file " + path);
  std::ostringstream text;
  text << in.rdbuf();
  return ParseRunConfig(text.str(), path);
}

Status ApplyConfigOverride(const std::string& assignment,
                           proto::RunConfig* config) {
  const size_t eq = assignment.find('=');
  if (eq == std::string::npos || eq == 0) {
    return InvalidArgumentError("override '" + assignment +
                                "' is not field.path=value");
  }
  const std::string path = assignment.substr(0, eq);
  const std::string value = assignment.substr(eq + 1);
  pb::Message* message = config;
  size_t start = 0;
  while (true) {
    const size_t dot = path.find('.', start);
    const std::string name = path.substr(start, dot - start);
    const pb::FieldDescriptor* field =
        message->GetDescriptor()->FindFieldByName(name);
    if (field == nullptr) {
      return InvalidArgumentError("override '" + assignment +
                                  "': " + message->GetDescriptor()->name() +
                                  " has no field '" + name + "'");
    }
    const bool last = dot == std::string::npos;
    if (field->is_repeated()) {
      if (!last || field->cpp_type() == pb::FieldDescriptor::CPPTYPE_MESSAGE) {
        return InvalidArgumentError("override '" + assignment +
                                    "': repeated field '" + name +
                                    "' cannot be overridden");
      }
      return ReplaceRepeatedScalar(assignment, field, value, message);
    }
    if (field->cpp_type() == pb::FieldDescriptor::CPPTYPE_MESSAGE) {
      if (last) {
        return InvalidArgumentError("override '" + assignment + "': '" + name +
                                    "' is a message; name one of its fields");
      }
      message = message->GetReflection()->MutableMessage(message, field);
      start = dot + 1;
      continue;
    }
    if (!last) {
      return InvalidArgumentError("override '" + assignment + "': '" + name +
                                  "' is not a message");
    }
    std::string text_value = value;
    if (field->cpp_type() == pb::FieldDescriptor::CPPTYPE_STRING &&
        (value.empty() || value.front() != '"')) {
      text_value = "\"" + pb::CEscape(value) + "\"";
    }
    FirstErrorCollector errors;
    pb::TextFormat::Parser parser;
    parser.RecordErrorsTo(&errors);
    if (!parser.ParseFieldValueFromString(text_value, field, message)) {
      return InvalidArgumentError(
          "override '" + assignment + "': bad value for " + field->full_name() +
          (errors.error().empty() ? std::string()
                                  : " (" + errors.error() + ")"));
    }
    return Status::Ok();
  }
}

Status ApplyConfigOverrides(const std::vector<std::string>& assignments,
                            proto::RunConfig* config) {
  for (const std::string& a : assignments) {
    XG_RETURN_IF_ERROR(ApplyConfigOverride(a, config));
  }
  return Status::Ok();
}

void RegisterConfigFlags(FlagSet* flags, ConfigFlags* config_flags) {
  flags->AddString("config", &config_flags->path,
                   "RunConfig text file (orchestration/configs/*.textproto)");
  flags->AddList("set", &config_flags->sets,
                 "config overrides field.path=value, all after one --set "
                 "(a second --set replaces the list), e.g. --set "
                 "learner.batch_size=32 replay.sampler=PRIORITIZED");
}

StatusOr<proto::RunConfig> LoadConfig(const ConfigFlags& config_flags) {
  if (config_flags.path.empty()) {
    return InvalidArgumentError("--config FILE is required");
  }
  XG_ASSIGN_OR_RETURN(proto::RunConfig config,
                      LoadRunConfigFile(config_flags.path));
  XG_RETURN_IF_ERROR(ApplyConfigOverrides(config_flags.sets, &config));
  return config;
}

Status ValidateEnvConfig(const proto::RunConfig& config) {
  const proto::EnvConfig& e = config.env();
  XG_RETURN_IF_ERROR(
      Require(e.protocol() != proto::EnvConfig::PROTOCOL_UNSPECIFIED,
              "env.protocol must be set"));
  XG_RETURN_IF_ERROR(Require(e.frame_skip() >= 1 && e.frame_skip() <= 16,
                             "env.frame_skip must be in [1, 16]"));
  // 1000: the simulator's TimeLimit (env::kMaxEpisodeSteps), which ends
  // every episode whatever a longer limit says.
  XG_RETURN_IF_ERROR(Require(e.max_frames() >= 1 && e.max_frames() <= 1000,
                             "env.max_frames must be in [1, 1000] (the "
                             "simulator's time limit)"));
  // A uint32 above INT_MAX converts to a negative int, which is rejected.
  XG_RETURN_IF_ERROR(ValidateStateSpec(StateSpecOf(config), "env."));
  // The simulator fixes Gymnasium's lap_complete_percent (0.95), and its
  // check is dead (tile 0 is visited at reset): a lap needs every tile. Any
  // other value would promise a rule no episode follows.
  XG_RETURN_IF_ERROR(
      Require(e.lap_complete_fraction() == 0.95,
              "env.lap_complete_fraction must be 0.95: the simulator keeps "
              "Gymnasium's lap rule, under which a lap needs every tile"));
  XG_RETURN_IF_ERROR(
      Require(e.skipped_tile_penalty() >= 0 && e.skipped_tile_penalty() <= 1000,
              "env.skipped_tile_penalty must be in [0, 1000]"));
  XG_RETURN_IF_ERROR(Require(e.skipped_tile_window() <= 50,
                             "env.skipped_tile_window must be in [0, 50]"));
  XG_RETURN_IF_ERROR(Require(e.brake() >= 0 && e.brake() <= 1,
                             "env.brake must be in [0, 1] (0: the paper's "
                             "0.2)"));
  // The discrete set's steer values (env/action.h DiscreteActionSet, which
  // transport does not link). That num_actions is 4 x their count is
  // checked where an env is stepped (agent::ActionSetOf): learner and
  // replay tests run action counts no env has.
  XG_RETURN_IF_ERROR(
      Require(e.steer_size() <= 9, "env.steer takes at most 9 values"));
  for (int i = 0; i < e.steer_size(); ++i) {
    XG_RETURN_IF_ERROR(
        Require(e.steer(i) >= -1 && e.steer(i) <= 1 &&
                    (i == 0 || e.steer(i) > e.steer(i - 1)),
                "env.steer values must be in [-1, 1] and strictly increasing"));
  }
  // The names env/render/canvas.h knows (transport does not link env).
  XG_RETURN_IF_ERROR(Require(e.state_backend().empty() ||
                                 e.state_backend() == "cpu" ||
                                 e.state_backend() == "osmesa",
                             "env.state_backend must be cpu or osmesa, got '" +
                                 e.state_backend() + "'"));
  return Status::Ok();
}

StateSpec StateSpecOf(const proto::RunConfig& config) {
  const proto::EnvConfig& e = config.env();
  StateSpec spec;
  spec.frame_stack = static_cast<int>(e.frame_stack());
  spec.frame_size = static_cast<int>(e.frame_size());
  spec.num_actions = static_cast<int>(e.num_actions());
  if (!e.state_backend().empty()) spec.state_backend = e.state_backend();
  return spec;
}

Status ValidateActorConfig(const proto::RunConfig& config) {
  const proto::ActorConfig& a = config.actor();
  const proto::EpsilonSchedule& eps = a.epsilon();
  XG_RETURN_IF_ERROR(Require(eps.start() >= 0 && eps.start() <= 1 &&
                                 eps.min() >= 0 && eps.min() <= eps.start(),
                             "actor.epsilon needs 0 <= min <= start <= 1"));
  if (eps.clock() == proto::GLOBAL_FRAMES) {
    XG_RETURN_IF_ERROR(Require(eps.decay_frames() >= 1,
                               "actor.epsilon.decay_frames must be >= 1 with "
                               "the GLOBAL_FRAMES clock"));
  } else {
    XG_RETURN_IF_ERROR(Require(eps.decay() > 0 && eps.decay() <= 1,
                               "actor.epsilon.decay must be in (0, 1]"));
  }
  XG_RETURN_IF_ERROR(Require(
      (eps.apex_base() == 0 && eps.apex_alpha() == 0) ||
          (eps.apex_base() > 0 && eps.apex_base() < 1 &&
           eps.apex_alpha() >= 0 && eps.apex_alpha() <= 64),
      "actor.epsilon.apex_base must be in (0, 1) and apex_alpha in [0, 64] "
      "(both 0: off)"));
  XG_RETURN_IF_ERROR(Require(
      a.chunk_transitions() >= 1 &&
          a.chunk_transitions() <= config.replay().max_chunk_transitions(),
      "actor.chunk_transitions must be in [1, replay.max_chunk_transitions]"));
  const proto::ReplayConfig& r = config.replay();
  if (r.samples_per_insert() > 0) {
    // A chunk is admitted whole; samples can pull the limiter's error down
    // to -tolerance, so a chunk needs chunk * spi <= 2 * tolerance.
    XG_RETURN_IF_ERROR(Require(
        a.chunk_transitions() * r.samples_per_insert() <=
            2 * r.samples_per_insert_tolerance(),
        "actor.chunk_transitions * replay.samples_per_insert must be <= "
        "2 * replay.samples_per_insert_tolerance (the chunk could never be "
        "inserted)"));
  }
  XG_RETURN_IF_ERROR(Require(a.max_unacked_chunks() >= 1,
                             "actor.max_unacked_chunks must be >= 1"));
  XG_RETURN_IF_ERROR(
      Require(a.ack_timeout_ms() >= 1, "actor.ack_timeout_ms must be >= 1"));
  XG_RETURN_IF_ERROR(
      Require(a.frame_encoding() != proto::FRAME_ENCODING_CHOICE_UNSPECIFIED,
              "actor.frame_encoding must be set"));
  XG_RETURN_IF_ERROR(Require(a.png_compression() <= 9,
                             "actor.png_compression must be in [0, 9]"));
  return Status::Ok();
}

Status ValidateReplayConfig(const proto::RunConfig& config) {
  const proto::ReplayConfig& r = config.replay();
  XG_RETURN_IF_ERROR(Require(r.capacity() >= 1 && r.capacity() <= (1ull << 32),
                             "replay.capacity must be in [1, 2^32]"));
  XG_RETURN_IF_ERROR(
      Require(r.sampler() != proto::ReplayConfig::SAMPLER_UNSPECIFIED,
              "replay.sampler must be UNIFORM or PRIORITIZED"));
  XG_RETURN_IF_ERROR(
      Require(r.priority_exponent() >= 0 && r.priority_exponent() <= 1,
              "replay.priority_exponent must be in [0, 1]"));
  XG_RETURN_IF_ERROR(
      Require(r.importance_exponent() >= 0 && r.importance_exponent() <= 1,
              "replay.importance_exponent must be in [0, 1]"));
  if (r.importance_anneal_samples() > 0) {
    XG_RETURN_IF_ERROR(Require(r.importance_exponent_final() >= 0 &&
                                   r.importance_exponent_final() <= 1,
                               "replay.importance_exponent_final must be in "
                               "[0, 1]"));
  }
  XG_RETURN_IF_ERROR(Require(
      r.min_size_to_sample() >= 1 && r.min_size_to_sample() <= r.capacity(),
      "replay.min_size_to_sample must be in "
      "[1, replay.capacity]"));
  XG_RETURN_IF_ERROR(Require(
      std::isfinite(r.samples_per_insert()) && r.samples_per_insert() >= 0,
      "replay.samples_per_insert must be >= 0"));
  if (r.samples_per_insert() > 0) {
    // Reverb: the error buffer must cover at least one insert's worth of
    // samples on each side, or the limiter can deadlock.
    XG_RETURN_IF_ERROR(Require(r.samples_per_insert_tolerance() >=
                                   std::max(1.0, r.samples_per_insert()),
                               "replay.samples_per_insert_tolerance must be >= "
                               "max(1, samples_per_insert)"));
  }
  XG_RETURN_IF_ERROR(Require(r.max_message_bytes() >= 1024,
                             "replay.max_message_bytes must be >= 1024"));
  XG_RETURN_IF_ERROR(Require(r.max_chunk_transitions() >= 1,
                             "replay.max_chunk_transitions must be >= 1"));
  XG_RETURN_IF_ERROR(
      Require(r.max_batch_size() >= 1, "replay.max_batch_size must be >= 1"));
  XG_RETURN_IF_ERROR(
      Require(r.max_pending_sample_requests() >= 1,
              "replay.max_pending_sample_requests must be >= 1"));
  XG_RETURN_IF_ERROR(Require(r.sndhwm() >= 1 && r.rcvhwm() >= 1,
                             "replay.sndhwm and replay.rcvhwm must be >= 1"));
  return Status::Ok();
}

Status ValidateLearnerConfig(const proto::RunConfig& config) {
  const proto::LearnerConfig& l = config.learner();
  XG_RETURN_IF_ERROR(Require(l.gamma() >= 0 && l.gamma() <= 1,
                             "learner.gamma must be in [0, 1]"));
  XG_RETURN_IF_ERROR(Require(l.gamma_p() >= 0 && l.gamma_p() <= 1,
                             "learner.gamma_p must be in [0, 1]"));
  XG_RETURN_IF_ERROR(
      Require(l.learning_rate() > 0, "learner.learning_rate must be > 0"));
  XG_RETURN_IF_ERROR(Require(
      l.learning_rate_final() >= 0 && std::isfinite(l.learning_rate_final()),
      "learner.learning_rate_final must be >= 0"));
  XG_RETURN_IF_ERROR(
      Require(l.learning_rate_final() == 0 || l.max_env_frames() > 0 ||
                  l.max_wall_time_s() > 0,
              "learner.learning_rate_final anneals over the budget: set "
              "learner.max_env_frames or learner.max_wall_time_s"));
  XG_RETURN_IF_ERROR(Require(
      l.batch_size() >= 1 && l.batch_size() <= config.replay().max_batch_size(),
      "learner.batch_size must be in [1, replay.max_batch_size]"));
  const proto::TargetUpdate& t = l.target_update();
  XG_RETURN_IF_ERROR(Require(
      (t.period_case() == proto::TargetUpdate::kEveryEpisodes &&
       t.every_episodes() >= 1) ||
          (t.period_case() == proto::TargetUpdate::kEverySteps &&
           t.every_steps() >= 1) ||
          (t.period_case() == proto::TargetUpdate::kPolyakTau &&
           t.polyak_tau() > 0 && t.polyak_tau() <= 1),
      "learner.target_update needs every_episodes >= 1, every_steps >= 1 or "
      "polyak_tau in (0, 1]"));
  XG_RETURN_IF_ERROR(
      Require(l.n_step() <= 64, "learner.n_step must be in [0, 64]"));
  // Transitions carry one n-step reward, discounted by learner.gamma; the
  // paper-mode P sums the same reward, so it must use the same discount.
  XG_RETURN_IF_ERROR(Require(
      l.n_step() <= 1 || !l.train_p() ||
          l.p_target_mode() != proto::LearnerConfig::P_PAPER ||
          l.gamma_p() == l.gamma(),
      "learner.gamma_p must equal learner.gamma for a paper-mode P with "
      "n_step > 1"));
  const proto::SuccessPConfig& sp = l.success_p();
  if (sp.train()) {
    XG_RETURN_IF_ERROR(Require(sp.gamma() > 0 && sp.gamma() <= 1,
                               "learner.success_p.gamma must be in (0, 1]"));
    XG_RETURN_IF_ERROR(
        Require(sp.policy_epsilon() >= 0 && sp.policy_epsilon() <= 1,
                "learner.success_p.policy_epsilon must be in [0, 1]"));
  }
  XG_RETURN_IF_ERROR(
      Require(!sp.lap_input() || (sp.train() && sp.time_input()),
              "learner.success_p.lap_input needs success_p.train and "
              "success_p.time_input (the lap left is the second side input)"));
  XG_RETURN_IF_ERROR(
      Require(!sp.side_inputs_to_head() || (sp.train() && sp.time_input()),
              "learner.success_p.side_inputs_to_head needs success_p.train "
              "and success_p.time_input (it gives the head the side inputs)"));
  XG_RETURN_IF_ERROR(Require(
      l.p_target_mode() != proto::LearnerConfig::P_TARGET_MODE_UNSPECIFIED,
      "learner.p_target_mode must be P_PAPER or P_SUCCESS"));
  XG_RETURN_IF_ERROR(Require(l.weights_broadcast_period() >= 1,
                             "learner.weights_broadcast_period must be >= 1"));
  XG_RETURN_IF_ERROR(Require(l.sample_timeout_ms() >= 1,
                             "learner.sample_timeout_ms must be >= 1"));
  return Status::Ok();
}

Status ValidateRunConfig(const proto::RunConfig& config) {
  XG_RETURN_IF_ERROR(ValidateEnvConfig(config));
  XG_RETURN_IF_ERROR(ValidateReplayConfig(config));
  XG_RETURN_IF_ERROR(ValidateActorConfig(config));
  XG_RETURN_IF_ERROR(ValidateLearnerConfig(config));
  return Status::Ok();
}

}  // namespace xgdrl::transport
