#include "explainer/explain_cli.h"

#include <chrono>
#include <fstream>
#include <iterator>

#include "common/file_read.h"
#include "common/flags.h"
#include "env/image/image.h"
#include "env/track_io.h"
#include "explainer/card.h"
#include "explainer/client.h"
#include "explainer/format.h"
#include "transport/config_loader.h"
#include "transport/frame_codec.h"

namespace xgdrl::explainer {
namespace {

constexpr int kExitError = 1;
constexpr int kExitDown = 2;

// A PNG (any channel count; colour is grayed with the paper's weights, gray
// stays exact) or a raw file of size*size gray bytes.
Status ReadFrame(const std::string& path, int size, proto::Frame* frame) {
  std::vector<uint8_t> gray;
  if (path.size() > 4 && path.substr(path.size() - 4) == ".png") {
    XG_ASSIGN_OR_RETURN(env::Image image, env::ReadRgb(path));
    if (image.width != size || image.height != size) {
      return InvalidArgumentError(path + " is " + std::to_string(image.width) +
                                  "x" + std::to_string(image.height) +
                                  ", expected " + std::to_string(size) + "x" +
                                  std::to_string(size));
    }
    XG_RETURN_IF_ERROR(
        env::ToGray(image.pixels, size, size, env::GrayWeights::kPaper, &gray));
    return transport::EncodeGrayFrame(gray.data(), size, size,
                                      proto::FRAME_PNG_GRAY8, 1, frame);
  }
  std::ifstream in(path, std::ios::binary);
  if (!in) return NotFoundError("cannot read " + path);
  std::string bytes((std::istreambuf_iterator<char>(in)),
                    std::istreambuf_iterator<char>());
  frame->set_height(size);
  frame->set_width(size);
  frame->set_encoding(proto::FRAME_RAW_GRAY8);
  frame->set_data(bytes);  // the service checks the size
  return Status::Ok();
}

StatusOr<std::vector<uint32_t>> ParseActions(const std::string& text) {
  std::vector<uint32_t> actions;
  if (text.empty()) return actions;
  XG_ASSIGN_OR_RETURN(std::vector<double> values, ParseDoubleList(text));
  for (double v : values) {
    if (v < 0 || v != static_cast<double>(static_cast<uint32_t>(v))) {
      return InvalidArgumentError("--actions: not an action index: " +
                                  std::to_string(v));
    }
    actions.push_back(static_cast<uint32_t>(v));
  }
  return actions;
}

int Fail(std::ostream& err, const Status& s) {
  err << "xgdrl-explain: " << s.message() << " (" << StatusCodeName(s.code())
      << ")" << std::endl;
  return s.code() == StatusCode::kDeadlineExceeded ||
                 s.code() == StatusCode::kUnavailable
             ? kExitDown
             : kExitError;
}

}  // namespace

int RunExplainCli(const std::vector<std::string>& args, std::ostream& out,
                  std::ostream& err) {
  const std::string usage =
      "usage: xgdrl-explain why|why-not|ground-truth|resources|status "
      "[flags] (--help)";
  if (args.empty()) {
    err << usage << std::endl;
    return kExitError;
  }
  const std::string command = args[0];
  if (command == "--help" || command == "-h") {
    out << usage << std::endl;
    return 0;
  }
  if (command != "why" && command != "why-not" && command != "ground-truth" &&
      command != "resources" && command != "status") {
    err << "xgdrl-explain: unknown command '" << command << "'\n"
        << usage << std::endl;
    return kExitError;
  }
  FlagSet flags("xgdrl-explain " + command,
                "Asks xgdrl-explainer about the agent's decisions.");
  std::string endpoint, config_path, card, track_file, actions_text;
  int64_t timeout_ms = command == "ground-truth" ? 600000 : 5000;
  int64_t actor = -1, action = -1, track_seed = -1, rollouts = 16, seed = 0,
          horizon = 0, rows = 0;
  double running_return = 0, epsilon = -1;
  bool json = false, history = false;
  std::vector<std::string> frames, sets;
  flags.AddString("endpoint", &endpoint,
                  "explainer address (default: endpoints.explainer of "
                  "--config, else tcp://127.0.0.1:5553)");
  flags.AddString("config", &config_path,
                  "RunConfig file (endpoint, env of snapshots)");
  flags.AddList("set", &sets, "config overrides a.b=v");
  flags.AddInt("timeout", &timeout_ms, "milliseconds to wait for the answer");
  flags.AddBool("json", &json, "print the reply as JSON");
  flags.AddString("card", &card, "write an explanation card PNG here");
  flags.AddInt("actor", &actor, "explain this live actor's current state");
  flags.AddList("frames", &frames,
                "three frames, oldest first (PNG, or raw 96x96 gray bytes)");
  flags.AddDouble("running-return", &running_return,
                  "the episode's return so far (paper-mode R_T for --frames)");
  flags.AddInt("track-seed", &track_seed, "snapshot state: the track seed");
  flags.AddString("track", &track_file,
                  "snapshot state: a track JSON file (read here, sent inline)");
  flags.AddString("actions", &actions_text,
                  "snapshot state: agent actions since reset, e.g. 4,4,1");
  flags.AddInt("action", &action,
               "why: the action to explain (default greedy); why-not: the "
               "alternative");
  flags.AddInt("rollouts", &rollouts, "ground truth: rollouts per action");
  flags.AddInt("seed", &seed, "ground truth: seed of the rollouts");
  flags.AddDouble("epsilon", &epsilon,
                  "ground truth: exploration (default: the actor's; 0 for "
                  "snapshots)");
  flags.AddInt("horizon", &horizon,
               "ground truth: agent steps per rollout (0: to the end)");
  flags.AddBool("history", &history, "resources: include past rows");
  flags.AddInt("rows", &rows, "resources: history rows (default 1000)");
  std::vector<std::string> rest(args.begin() + 1, args.end());
  Status parsed = flags.Parse(rest);
  if (!parsed.ok()) return Fail(err, parsed);
  if (flags.help_requested()) {
    out << flags.Usage();
    return 0;
  }
  if (!flags.positional().empty()) {
    return Fail(err, InvalidArgumentError("unexpected argument '" +
                                          flags.positional()[0] + "'"));
  }
  proto::RunConfig config;
  if (!config_path.empty()) {
    transport::ConfigFlags cf{config_path, sets};
    StatusOr<proto::RunConfig> loaded = transport::LoadConfig(cf);
    if (!loaded.ok()) return Fail(err, loaded.status());
    config = *loaded;
  }
  if (endpoint.empty()) endpoint = config.endpoints().explainer();
  if (endpoint.empty()) endpoint = "tcp://127.0.0.1:5553";
  const int frame_size = config.env().frame_size() > 0
                             ? int(config.env().frame_size())
                             : StateSpec{}.frame_size;

  // The state a why / why-not / ground-truth request is about.
  proto::StateSource state;
  const int sources =
      (actor >= 0) + !frames.empty() + (track_seed >= 0 || !track_file.empty());
  if (command != "resources" && command != "status") {
    if (sources != 1) {
      return Fail(err, InvalidArgumentError(
                           "name one state: --actor N, --frames A B C, or "
                           "--track-seed/--track with --actions"));
    }
    if (actor >= 0) {
      state.set_actor_id(static_cast<uint32_t>(actor));
    } else if (!frames.empty()) {
      proto::FrameSet* set = state.mutable_frames();
      for (const std::string& path : frames) {
        Status s = ReadFrame(path, frame_size, set->add_frames());
        if (!s.ok()) return Fail(err, s);
      }
      if (flags.WasSet("running-return")) {
        set->set_running_return(running_return);
      }
    } else {
      proto::EpisodeSnapshot* snapshot = state.mutable_snapshot();
      if (!track_file.empty()) {
        // Read here and sent inline: the explainer opens no client paths.
        StatusOr<std::string> json =
            ReadSmallRegularFile(track_file, env::kMaxTrackJsonBytes);
        if (!json.ok()) return Fail(err, json.status().WithContext("--track"));
        snapshot->set_track_json(*std::move(json));
      } else {
        snapshot->set_track_seed(static_cast<uint64_t>(track_seed));
      }
      StatusOr<std::vector<uint32_t>> actions = ParseActions(actions_text);
      if (!actions.ok()) return Fail(err, actions.status());
      snapshot->mutable_actions()->Add(actions->begin(), actions->end());
      proto::EnvConfig env = config.env();
      if (env.protocol() == proto::EnvConfig::PROTOCOL_UNSPECIFIED) {
        env.set_protocol(proto::EnvConfig::PAPER);  // the paper's defaults
        env.set_frame_skip(3);
        env.set_max_frames(1000);
        const StateSpec paper;
        env.set_frame_stack(static_cast<uint32_t>(paper.frame_stack));
        env.set_frame_size(static_cast<uint32_t>(paper.frame_size));
        env.set_num_actions(static_cast<uint32_t>(paper.num_actions));
        env.set_gas_reward_scale(1.5);
        env.set_negative_streak_limit(25);
        env.set_negative_streak_after_steps(100);
        env.set_end_on_negative_return(true);
      }
      *snapshot->mutable_env() = env;
    }
  }

  transport::Context context;
  // With CURVE in the config (--config and --set), the query is a CURVE
  // client like the cluster's own processes.
  if (Status s = transport::ConfigureContext(config.endpoints(), &context);
      !s.ok()) {
    return Fail(err, s);
  }
  StatusOr<std::unique_ptr<ExplainClient>> client =
      ExplainClient::Connect(&context, endpoint);
  if (!client.ok()) return Fail(err, client.status());
  const std::chrono::milliseconds timeout(timeout_ms);

  if (command == "why" || command == "why-not") {
    proto::ExplainRequest request;
    *request.mutable_state() = state;
    request.set_question(command == "why" ? proto::WHY : proto::WHY_NOT);
    if (action >= 0) request.set_action(static_cast<uint32_t>(action));
    if (command == "why-not" && action < 0) {
      return Fail(err, InvalidArgumentError("why-not needs --action B"));
    }
    request.set_include_frames(!card.empty());
    StatusOr<proto::Explanation> e = (*client)->Explain(request, timeout);
    if (!e.ok()) return Fail(err, e.status());
    if (!card.empty()) {
      Status s = WriteCard(*e, frame_size, card);
      if (!s.ok()) return Fail(err, s);
    }
    out << (json ? ToJson(*e) + "\n" : FormatExplanation(*e));
    if (!card.empty() && !json) out << "card: " << card << "\n";
    return 0;
  }
  if (command == "ground-truth") {
    proto::GroundTruthRequest request;
    *request.mutable_state() = state;
    request.set_rollouts_per_action(static_cast<uint32_t>(rollouts));
    request.set_seed(static_cast<uint64_t>(seed));
    if (epsilon >= 0) request.set_epsilon(epsilon);
    request.set_horizon_steps(static_cast<uint32_t>(horizon));
    StatusOr<proto::GroundTruthReply> gt =
        (*client)->GroundTruth(request, timeout);
    if (!gt.ok()) return Fail(err, gt.status());
    out << (json ? ToJson(*gt) + "\n" : FormatGroundTruth(*gt));
    return 0;
  }
  if (command == "resources") {
    proto::ResourcesRequest request;
    request.set_history(history);
    request.set_max_history_rows(static_cast<uint32_t>(rows));
    StatusOr<proto::ResourcesReply> r = (*client)->Resources(request, timeout);
    if (!r.ok()) return Fail(err, r.status());
    out << (json ? ToJson(*r) + "\n" : FormatResources(*r));
    return 0;
  }
  StatusOr<proto::ExplainerStatus> st = (*client)->GetStatus(timeout);
  if (!st.ok()) return Fail(err, st.status());
  if (json) {
    out << ToJson(*st) << "\n";
  } else {
    out << "weights v" << st->weights_version() << ", actors";
    for (uint32_t a : st->actors()) out << " " << a;
    out << (st->actors_size() == 0 ? " none" : "") << ", requests "
        << st->requests() << ", errors " << st->errors()
        << ", resource reports " << st->resource_reports() << ", actor states "
        << st->actor_states() << "\n";
  }
  return 0;
}

}  // namespace xgdrl::explainer
