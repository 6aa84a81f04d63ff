#include "actor/actor.h"

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <iomanip>

#include "accounting/actor_counters.h"
#include "common/seed.h"
#include "env/action.h"
#include "env/env_wrappers.h"
#include "env/render/renderer.h"
#include "transport/config_loader.h"
#include "transport/envelope.h"
#include "transport/wire_limits.h"

namespace xgdrl::actor {
namespace {

using std::chrono::milliseconds;

// Stream tags for DeriveSeed, so the action RNG and the tracks never share
// a seed.
constexpr uint64_t kActionStream = 0xAC7104;
constexpr uint64_t kTrackStream = 0x7EAC4;

// Replies the actor reads are acks and weights; weights of two paper-sized
// networks are well under this.
constexpr size_t kMaxAckBytes = 1 << 20;

}  // namespace

StatusOr<std::unique_ptr<Actor>> Actor::Create(const proto::RunConfig& config,
                                               const ActorOptions& options,
                                               transport::Context* context) {
  XG_CHECK(options.log != nullptr);
  XG_RETURN_IF_ERROR(transport::ValidateEnvConfig(config));
  XG_RETURN_IF_ERROR(transport::ValidateActorConfig(config));
  XG_RETURN_IF_ERROR(agent::ActionSetOf(config.env()).status());
  const StateSpec spec = transport::StateSpecOf(config);
  const proto::Endpoints& ep = config.endpoints();
  if (ep.replay().empty() || ep.weights().empty() ||
      ep.learner_stats().empty()) {
    return InvalidArgumentError(
        "endpoints.replay, endpoints.weights and endpoints.learner_stats "
        "must be set");
  }

  transport::SocketOptions replay_options;
  replay_options.max_message_bytes = kMaxAckBytes;
  // Short: a full queue (replay away) must not stall stepping for long; the
  // stream retries on its next Pump.
  replay_options.send_timeout_ms = 100;
  replay_options.send_hwm =
      static_cast<int>(config.actor().max_unacked_chunks());
  XG_ASSIGN_OR_RETURN(
      transport::Socket replay,
      transport::Socket::Create(context, transport::SocketKind::kDealer,
                                replay_options));
  XG_RETURN_IF_ERROR(replay.Connect(ep.replay()));

  XG_ASSIGN_OR_RETURN(
      transport::WeightsSubscriber weights,
      transport::WeightsSubscriber::Connect(context, ep.weights()));

  transport::SocketOptions stats_options;
  stats_options.max_message_bytes = kMaxAckBytes;
  stats_options.send_timeout_ms = 0;
  stats_options.send_hwm = 1000;
  XG_ASSIGN_OR_RETURN(
      transport::Socket stats,
      transport::Socket::Create(context, transport::SocketKind::kDealer,
                                stats_options));
  XG_RETURN_IF_ERROR(stats.Connect(ep.learner_stats()));

  std::unique_ptr<Actor> actor(new Actor(config, options, std::move(replay),
                                         std::move(weights), std::move(stats)));
  XG_ASSIGN_OR_RETURN(actor->env_, agent::CreateEnv(spec));
  actor->agent_env_ =
      std::make_unique<agent::AgentEnv>(actor->env_.get(), config.env());

  StreamOptions so;
  so.actor_id = options.actor_id;
  so.incarnation = options.incarnation;
  so.chunk_transitions = config.actor().chunk_transitions();
  so.max_unacked_chunks = config.actor().max_unacked_chunks();
  so.ack_timeout = milliseconds(config.actor().ack_timeout_ms());
  so.frame_size = static_cast<uint32_t>(spec.frame_size);
  so.encoding = config.actor().frame_encoding() == proto::ENCODE_RAW
                    ? proto::FRAME_RAW_GRAY8
                    : proto::FRAME_PNG_GRAY8;
  so.png_level = static_cast<int>(config.actor().png_compression());
  so.max_reply_bytes = kMaxAckBytes;
  actor->stream_ =
      std::make_unique<ExperienceStream>(so, &actor->replay_, options.log);
  if (!options.counters_path.empty()) {
    XG_ASSIGN_OR_RETURN(actor->counters_,
                        CounterFile::Create(options.counters_path,
                                            accounting::kNumActorCounters));
    actor->counters_->Set(accounting::kActorId, options.actor_id);
    actor->counters_->Set(accounting::kIncarnation, options.incarnation);
    actor->counters_->Set(accounting::kPid, static_cast<uint64_t>(::getpid()));
  }
  // The explainer (if configured) gets this actor's resource reports and,
  // about every 0.25 s, its latest state. Both never block the loop.
  if (!ep.explainer().empty()) {
    XG_ASSIGN_OR_RETURN(actor->reporter_,
                        monitoring::StartClusterReporter(
                            config, *context, "actor", options.actor_id));
    monitoring::ActorStatePublisherOptions po;
    po.endpoint = ep.explainer();
    po.actor_id = options.actor_id;
    po.incarnation = options.incarnation;
    if (context->curve() != nullptr) po.curve = *context->curve();
    XG_ASSIGN_OR_RETURN(actor->state_publisher_,
                        monitoring::ActorStatePublisher::Create(po));
  }
  return actor;
}

void Actor::PublishCounters() {
  if (counters_ == nullptr) return;
  const StreamCounters& c = stream_->counters();
  counters_->Set(accounting::kStreamTransitions, c.transitions);
  counters_->Set(accounting::kSealedTransitions, c.transitions_sealed);
  counters_->Set(accounting::kAckedTransitions, c.transitions_acked);
  counters_->Set(accounting::kChunksLostByReplay, c.chunks_lost_by_replay);
  counters_->Set(accounting::kEpisodes, summary_.episodes);
}

void Actor::PublishState(uint64_t track_seed, uint32_t episode) {
  if (state_publisher_ == nullptr || !state_publisher_->Due()) return;
  monitoring::ActorStateData data;
  const env::FrameStack& frames = env_->frames();
  for (int f = 0; f < frames.depth(); ++f) {
    const uint8_t* begin = stack_pixels_.data() + f * frames.frame_size();
    data.frames.emplace_back(begin, begin + frames.frame_size());
  }
  data.frame_size = static_cast<uint32_t>(policy_.spec().frame_size);
  data.track_seed = track_seed;
  data.actions = episode_actions_;
  data.env = config_.env();
  data.epsilon = epsilon_.value();
  data.episode = episode;
  data.step = static_cast<uint32_t>(agent_env_->agent_steps());
  data.weights_version = policy_.version();
  data.running_return = agent_env_->episode_return();
  data.tiles_left_behind = env::TilesLeftBehind(env_->sim());
  data.lap_left = env::LapLeftFraction(env_->sim());
  state_publisher_->Publish(std::move(data));
}

Actor::Actor(const proto::RunConfig& config, const ActorOptions& options,
             transport::Socket replay, transport::WeightsSubscriber weights,
             transport::Socket stats)
    : config_(config),
      options_(options),
      replay_(std::move(replay)),
      weights_(std::move(weights)),
      stats_(std::move(stats)),
      policy_(transport::StateSpecOf(config)),
      epsilon_(config.actor().epsilon(), options.actor_id,
               std::max(1u, config.actor().num_actors())),
      n_step_(config.learner().n_step(), config.learner().gamma()),
      rng_(DeriveSeed(config.seed(),
                      {kActionStream, options.actor_id, options.incarnation})) {
}

std::ostream& Actor::Log() {
  return *options_.log << "xgdrl-actor[" << options_.actor_id << "]: ";
}

void Actor::PollWeights() {
  StatusOr<std::optional<proto::WeightsUpdate>> update = weights_.Poll();
  if (update.status().code() == StatusCode::kInvalidArgument) {
    ++summary_.weights_rejected;
    Log() << "rejected a weights message: " << update.status() << std::endl;
    return;
  }
  if (!update.ok()) {
    if (update.status().code() != StatusCode::kCancelled) {
      Log() << "weights socket: " << update.status() << std::endl;
    }
    return;
  }
  if (!update->has_value()) return;
  StatusOr<bool> installed = policy_.Install(**update);
  if (!installed.ok()) {
    ++summary_.weights_rejected;
    Log() << "rejected weights version " << (*update)->version() << ": "
          << installed.status() << std::endl;
    return;
  }
  if (*installed) {
    ++summary_.weights_installed;
    summary_.weights_version = policy_.version();
    epsilon_.ObserveLearner(policy_.learner_step(), policy_.env_frames());
    Log() << "weights " << policy_.version() << " (learner step "
          << policy_.learner_step() << ")" << std::endl;
  }
}

StatusOr<bool> Actor::AwaitFirstWeights(
    const std::function<bool()>& should_stop) {
  const milliseconds wait(config_.actor().first_weights_wait_ms());
  const auto deadline = std::chrono::steady_clock::now() + wait;
  std::vector<bool> ready;
  while (true) {
    PollWeights();
    if (policy_.has_q()) return true;
    if (should_stop()) return false;
    const auto left = std::chrono::duration_cast<milliseconds>(
        deadline - std::chrono::steady_clock::now());
    if (left <= milliseconds(0)) {
      return DeadlineExceededError(
          "no weights from " + config_.endpoints().weights() + " within " +
          std::to_string(wait.count()) + " ms (actor.first_weights_wait_ms)");
    }
    // Short slices: should_stop is a flag, not a socket.
    XG_RETURN_IF_ERROR(transport::PollReadable(
        {weights_.socket()}, std::min(left, milliseconds(50)), &ready));
  }
}

void Actor::DrainStatsReplies() {
  while (true) {
    StatusOr<std::vector<zmq::message_t>> msg = stats_.Receive(milliseconds(0));
    if (!msg.ok()) return;
  }
}

void Actor::SendEpisodeStats(const proto::EpisodeStats& stats) {
  DrainStatsReplies();
  proto::Envelope envelope;
  envelope.set_request_id(next_stats_request_id_++);
  *envelope.mutable_episode_stats() = stats;
  Status s = stats_.Send(transport::EncodeEnvelope(std::move(envelope)));
  if (!s.ok()) {
    ++summary_.stats_dropped;
    Log() << "episode stats of episode " << stats.episode()
          << " not delivered to the learner: " << s << std::endl;
  }
}

StatusOr<uint64_t> Actor::AddNewestFrame() {
  const env::FrameStack& frames = env_->frames();
  stack_pixels_.resize(frames.size());
  state_.resize(frames.size());
  frames.WriteUint8(stack_pixels_.data());
  frames.WriteFloat(state_.data());
  return stream_->AddFrame(stack_pixels_.data() +
                           (frames.depth() - 1) * frames.frame_size());
}

StatusOr<bool> Actor::WaitForRoom(const std::function<bool()>& should_stop) {
  while (stream_->full()) {
    if (should_stop()) return false;
    XG_RETURN_IF_ERROR(stream_->Pump(milliseconds(50)));
    PollWeights();
  }
  return true;
}

StatusOr<bool> Actor::RunEpisode(const std::function<bool()>& should_stop) {
  const uint32_t episode = static_cast<uint32_t>(summary_.episodes);
  const uint64_t track_seed = DeriveSeed(
      config_.seed(),
      {kTrackStream, options_.actor_id, options_.incarnation, episode});
  XG_RETURN_IF_ERROR(agent_env_->Reset(track_seed));
  episode_actions_.clear();
  XG_ASSIGN_OR_RETURN(uint64_t first, AddNewestFrame());
  PublishState(track_seed, episode);
  n_step_.Clear();
  // At the start the stack repeats the first frame (proto/wire.proto).
  std::deque<uint64_t> ids(policy_.spec().frame_stack, first);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  std::uniform_int_distribution<int> any_action(0,
                                                policy_.spec().num_actions - 1);
  double sum_q = 0, sum_p = 0, sum_pi = 0;
  uint64_t q_steps = 0, p_steps = 0;
  agent::AgentStep step;
  float lap_left = env::LapLeftFraction(env_->sim());  // of the state s
  while (true) {
    PollWeights();
    XG_ASSIGN_OR_RETURN(bool room, WaitForRoom(should_stop));
    if (!room || should_stop()) return false;
    XG_RETURN_IF_ERROR(stream_->Pump(milliseconds(0)));

    // Draw both numbers every step so the random stream does not depend on
    // whether weights have arrived.
    const double u = unit(rng_);
    int action = any_action(rng_);
    if (policy_.has_q()) {
      const std::vector<float>& q = policy_.Q(state_.data());
      if (u >= epsilon_.value()) action = agent::ArgMax(q);
      const double running_return = agent_env_->episode_return();
      for (float v : q) {
        sum_q += v;
        if (v > 0 && running_return > 0) {
          sum_pi += 1.0 + 0.5 * std::log10(v / running_return);
        }
      }
      ++q_steps;
      if (policy_.has_p()) {
        for (float v : policy_.P(state_.data())) sum_p += v;
        ++p_steps;
      }
    }
    const uint32_t step_index =
        static_cast<uint32_t>(agent_env_->agent_steps());
    XG_ASSIGN_OR_RETURN(step, agent_env_->StepDiscrete(action));
    epsilon_.Step();
    ++summary_.agent_steps;
    // At once: a kill from here on must find this step counted.
    if (counters_ != nullptr) {
      counters_->Set(accounting::kAgentSteps, summary_.agent_steps);
      counters_->Set(accounting::kEnvFrames, summary_.env_frames);
    }
    summary_.env_frames += step.env_frames;

    XG_ASSIGN_OR_RETURN(uint64_t frame_id, AddNewestFrame());
    episode_actions_.push_back(static_cast<uint32_t>(action));
    if (!step.done()) PublishState(track_seed, episode);
    proto::Transition t;
    for (uint64_t id : ids) t.add_obs_frame_ids(id);
    ids.pop_front();
    ids.push_back(frame_id);
    for (uint64_t id : ids) t.add_next_obs_frame_ids(id);
    t.set_action(static_cast<uint32_t>(action));
    t.set_reward(static_cast<float>(step.reward));
    t.set_terminal(step.terminal);
    t.set_truncated(step.truncated);
    t.set_lap_finished(step.lap_finished);
    t.set_episode(episode);
    t.set_step(step_index);
    t.set_lap_left(lap_left);
    lap_left = env::LapLeftFraction(env_->sim());  // s' now, s next step
    t.set_next_lap_left(lap_left);
    ready_.clear();
    n_step_.Add(t, &ready_);
    for (size_t i = 0; i < ready_.size(); ++i) {
      if (i > 0) {  // an episode end emits up to n transitions at once
        XG_ASSIGN_OR_RETURN(bool more_room, WaitForRoom(should_stop));
        if (!more_room) return false;
      }
      XG_RETURN_IF_ERROR(stream_->AddTransition(ready_[i]));
    }
    PublishCounters();
    if (step.done()) break;
  }
  // Seal the episode's tail so the replay has it without waiting for the
  // next episode's steps.
  XG_ASSIGN_OR_RETURN(bool room, WaitForRoom(should_stop));
  if (room) stream_->Flush();

  const double num_actions = policy_.spec().num_actions;
  proto::EpisodeStats stats;
  stats.set_actor_id(options_.actor_id);
  stats.set_incarnation(options_.incarnation);
  stats.set_episode(episode);
  stats.set_episode_return(agent_env_->episode_return());
  stats.set_length(static_cast<uint32_t>(agent_env_->agent_steps()));
  stats.set_tiles_visited(static_cast<uint32_t>(env_->sim().tiles_visited()));
  stats.set_tiles_total(static_cast<uint32_t>(env_->sim().tiles_total()));
  stats.set_lap_finished(step.lap_finished);
  stats.set_epsilon(epsilon_.value());
  stats.set_weights_version(policy_.version());
  stats.set_frames(static_cast<uint64_t>(agent_env_->env_frames()));
  if (q_steps > 0) {
    stats.set_mean_q(sum_q / (q_steps * num_actions));
    stats.set_mean_p_introspection(sum_pi / (q_steps * num_actions));
  }
  if (p_steps > 0) stats.set_mean_p_learning(sum_p / (p_steps * num_actions));
  SendEpisodeStats(stats);
  ++summary_.episodes;
  PublishCounters();
  summary_.last_return = stats.episode_return();
  Log() << std::fixed << std::setprecision(2) << "episode " << episode
        << " return " << stats.episode_return() << " length " << stats.length()
        << " frames " << stats.frames() << " tiles " << stats.tiles_visited()
        << "/" << stats.tiles_total() << " lap "
        << (stats.lap_finished() ? 1 : 0) << std::setprecision(4) << " epsilon "
        << stats.epsilon() << " weights " << stats.weights_version()
        << std::defaultfloat << std::endl;
  return room;
}

Status Actor::Run(const std::function<bool()>& should_stop) {
  const uint32_t max_episodes = config_.actor().max_episodes();
  Log() << "actor " << options_.actor_id << " incarnation "
        << options_.incarnation << ": replay " << config_.endpoints().replay()
        << ", weights " << config_.endpoints().weights() << ", stats "
        << config_.endpoints().learner_stats() << std::endl;
  // A stop while waiting skips the episodes (an episode resets the env and
  // streams its first frame before it checks should_stop) but not the tail.
  bool weights_or_no_wait = true;
  if (config_.actor().first_weights_wait_ms() > 0) {
    XG_ASSIGN_OR_RETURN(weights_or_no_wait, AwaitFirstWeights(should_stop));
  }
  while (weights_or_no_wait &&
         (max_episodes == 0 || summary_.episodes < max_episodes)) {
    XG_ASSIGN_OR_RETURN(bool finished, RunEpisode(should_stop));
    if (!finished) break;
  }
  // Drain: seal the rest and give the replay a bounded time to ack it.
  const auto deadline =
      ExperienceStream::Clock::now() +
      std::min(milliseconds(5000),
               2 * milliseconds(config_.actor().ack_timeout_ms()));
  stream_->BeginDrain();
  while (!stream_->idle() && ExperienceStream::Clock::now() < deadline) {
    if (!stream_->full()) stream_->Flush();
    XG_RETURN_IF_ERROR(stream_->Pump(milliseconds(50)));
    PublishCounters();
  }
  PublishCounters();
  if (counters_ != nullptr) counters_->Set(accounting::kStoppedCleanly, 1);
  const StreamCounters& c = stream_->counters();
  Log() << "stopped: episodes " << summary_.episodes << ", agent steps "
        << summary_.agent_steps << ", env frames " << summary_.env_frames
        << ", transitions " << c.transitions << ", acknowledged "
        << c.transitions_acked << ", chunks " << c.chunks_sealed << " (sends "
        << c.sends << ", resends " << c.resends << ", ack timeouts "
        << c.ack_timeouts << ", retry-later " << c.retry_later
        << ", lost by replay " << c.chunks_lost_by_replay
        << "), not acknowledged: " << stream_->DescribeUnacked() << ", weights "
        << summary_.weights_version << " (" << summary_.weights_installed
        << " installed, " << summary_.weights_rejected
        << " rejected), stats not delivered " << summary_.stats_dropped
        << std::endl;
  return Status::Ok();
}

}  // namespace xgdrl::actor
