#include "learner/learner.h"

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <optional>
#include <sstream>

#include "common/status_file.h"
#include "learner/async_decoder.h"
#include "learner/checkpoint.h"
#include "learner/schedule.h"
#include "transport/config_loader.h"
#include "transport/control_auth.h"
#include "transport/envelope.h"
#include "transport/wire_limits.h"

namespace xgdrl::learner {
namespace {

using std::chrono::milliseconds;

constexpr milliseconds kReplyMargin{1000};
constexpr milliseconds kMinBackoff{100};
constexpr milliseconds kMaxBackoff{5000};
constexpr auto kRepublishPeriod = std::chrono::seconds(2);
constexpr auto kFlushPeriod = std::chrono::seconds(1);
constexpr auto kWaitLogPeriod = std::chrono::seconds(10);

double Seconds(std::chrono::steady_clock::duration d) {
  return std::chrono::duration<double>(d).count();
}

// Every stored transition adds about one frame; the slack covers episode
// starts and frames the replay evicted but a batch in flight still holds.
// A replay whose frames fit in kMaxDecodedFrames (about 75 MB of 96x96
// pixels, plus the encoded bytes) is cached whole, so each frame is inflated
// about once: the paper preset's 5,000-transition replay (6,393 frames; at
// a 4,096 cap the paper run inflated ~2,300 frames/s, 9% of the learner's
// time). A larger replay is sampled almost without repeats (a 16k cache
// over a 200k replay hit ~8% of frames), so a cache of kMaxDecodedFrames
// would save a few percent of the inflates for about 115 MB (8,192 frames
// of 9,216 pixels plus their PNG bytes); it gets
// kSmallDecodedFrames (the decoder grows it to two batches' frames if a
// batch needs more), and the learner's memory does not grow with the replay.
constexpr uint64_t kMaxDecodedFrames = 8192;
constexpr uint64_t kSmallDecodedFrames = 1024;

}  // namespace

int DecoderCacheFrames(const proto::RunConfig& config) {
  const uint64_t frames =
      config.replay().capacity() + config.replay().capacity() / 8 +
      4 * config.env().frame_stack() * config.learner().batch_size();
  return static_cast<int>(frames <= kMaxDecodedFrames ? frames
                                                      : kSmallDecodedFrames);
}

StatusOr<std::unique_ptr<Learner>> Learner::Create(
    const proto::RunConfig& config, const LearnerOptions& options,
    transport::Context* context) {
  XG_CHECK(options.log != nullptr) << "LearnerOptions.log is required";
  XG_RETURN_IF_ERROR(transport::ValidateEnvConfig(config));
  XG_RETURN_IF_ERROR(transport::ValidateLearnerConfig(config));
  const proto::Endpoints& ep = config.endpoints();
  if (ep.replay().empty() || ep.weights().empty() ||
      ep.learner_stats().empty()) {
    return InvalidArgumentError(
        "endpoints.replay, endpoints.weights and endpoints.learner_stats are "
        "required");
  }
  if (options.resume && options.checkpoint_path.empty()) {
    return InvalidArgumentError("--resume needs a checkpoint path");
  }
  std::unique_ptr<Learner> l(new Learner(config, options));
  const proto::LearnerConfig& lc = config.learner();
  l->pool_ = std::make_unique<nn::ThreadPool>(
      std::max<int>(1, static_cast<int>(lc.num_threads())));
  XG_ASSIGN_OR_RETURN(CoreConfig core_config, CoreConfigFromRunConfig(config));
  XG_ASSIGN_OR_RETURN(l->core_,
                      UpdateCore::Create(core_config, l->pool_.get()));
  l->decoder_ = std::make_unique<AsyncDecoder>(transport::StateSpecOf(config),
                                               DecoderCacheFrames(config));
  l->prioritized_ =
      config.replay().sampler() == proto::ReplayConfig::PRIORITIZED;
  l->request_items_ =
      lc.batch_size() *
      ((lc.train_p() || lc.success_p().train()) && lc.p_own_batch() ? 2 : 1);
  if (l->request_items_ > config.replay().max_batch_size()) {
    return InvalidArgumentError(
        "learner.p_own_batch samples 2 x learner.batch_size items per update, "
        "more than replay.max_batch_size");
  }

  if (options.resume) {
    XG_ASSIGN_OR_RETURN(proto::LearnerCheckpointHeader h,
                        LoadLearnerCheckpoint(options.checkpoint_path,
                                              l->core_.get(), &l->q_ensemble_));
    l->step_ = h.learner_step();
    if (!l->q_ensemble_.empty()) {
      *options.log << "xgdrl-learner: the checkpoint's Q ensemble of "
                   << 1 + l->q_ensemble_.size()
                   << " networks is broadcast until the first update"
                   << std::endl;
    }
    l->weights_version_ = h.weights_version();
    l->episodes_ = h.episodes();
    l->episodes_at_target_copy_ = h.episodes_at_target_copy();
    l->step_at_target_copy_ = h.step_at_target_copy();
    l->target_copies_ = h.target_copies();
    l->wall_offset_s_ = h.wall_time_s();
    l->samples_ = h.samples();
    l->env_frames_ = h.env_frames();
    if (!options.metrics_dir.empty()) {
      // Episodes counted after the checkpoint stay counted (they are in
      // episodes.csv): continue after them rather than number them again.
      XG_ASSIGN_OR_RETURN(
          EpisodesAfter after,
          EpisodesAfterCheckpoint(options.metrics_dir + "/episodes.csv",
                                  l->episodes_));
      if (after.last_episode > l->episodes_) {
        *options.log << "xgdrl-learner: episodes.csv has episodes "
                     << l->episodes_ + 1 << ".." << after.last_episode
                     << " beyond the checkpoint; continuing after them"
                     << std::endl;
        l->episodes_ = after.last_episode;
        l->env_frames_ += after.frames;
      }
    }
    *options.log << "xgdrl-learner: resumed from " << options.checkpoint_path
                 << " at step " << l->step_ << ", weights version "
                 << l->weights_version_ << ", " << l->episodes_ << " episodes"
                 << std::endl;
  }
  if (!options.metrics_dir.empty()) {
    XG_RETURN_IF_ERROR(l->metrics_.Open(options.metrics_dir, options.resume));
    l->metrics_open_ = true;
  }
  if (!options.checkpoint_path.empty()) {
    const std::filesystem::path dir =
        std::filesystem::path(options.checkpoint_path).parent_path();
    std::error_code ec;
    if (!dir.empty()) std::filesystem::create_directories(dir, ec);
  }

  XG_ASSIGN_OR_RETURN(l->publisher_,
                      WeightsPublisher::Create(context, ep.weights()));
  Learner* self = l.get();
  StatsServer::Handlers handlers;
  handlers.on_episode = [self](const proto::EpisodeStats& s) {
    self->OnEpisode(s);
  };
  handlers.on_resources = [self](const proto::ResourceReport& r) {
    if (!self->metrics_open_) return;
    const double unix_time_s =
        std::chrono::duration<double>(
            std::chrono::system_clock::now().time_since_epoch())
            .count();
    const Status s = self->metrics_.WriteResources(r, unix_time_s);
    if (!s.ok()) *self->options_.log << "xgdrl-learner: " << s << std::endl;
  };
  handlers.on_control = [self](const proto::Control& c) {
    return self->OnControl(c);
  };
  XG_ASSIGN_OR_RETURN(l->stats_,
                      StatsServer::Create(context, ep.learner_stats(),
                                          std::move(handlers), options.log));
  XG_ASSIGN_OR_RETURN(
      l->replay_,
      ReplayClient::Create(
          context, ep.replay(),
          static_cast<int64_t>(config.replay().max_message_bytes() > 0
                                   ? config.replay().max_message_bytes()
                                   : transport::kDefaultReplayMessageBytes),
          options.log));
  StatsServer* stats = l->stats_.get();
  l->replay_->AddSideSocket(stats->socket(),
                            [stats] { stats->HandleReadable(); });
  l->replay_->set_idle([self] { self->OnIdle(); });
  l->replay_->set_should_stop([self] { return self->Stopping(); });
  return l;
}

double Learner::WallTime() const {
  return wall_offset_s_ + Seconds(Clock::now() - start_);
}

bool Learner::BudgetReached() const {
  return BudgetProgress(config_.learner(), env_frames_, WallTime()) >= 1.0;
}

bool Learner::Stopping() const {
  return shutdown_message_ || (should_stop_ && should_stop_());
}

double Learner::updates_per_second() const {
  const double t = Seconds(Clock::now() - start_);
  return t > 0 ? (step_ - run_start_step_) / t : 0.0;
}

void Learner::CopyTargets() {
  core_->CopyTargets();
  ++target_copies_;
  step_at_target_copy_ = step_;
  episodes_at_target_copy_ = episodes_;
}

void Learner::OnEpisode(const proto::EpisodeStats& stats) {
  ++episodes_;
  env_frames_ += stats.frames();
  if (metrics_open_) {
    const Status s = metrics_.WriteEpisode(episodes_, stats, step_, WallTime());
    if (!s.ok()) *options_.log << "xgdrl-learner: " << s << std::endl;
  }
  const proto::TargetUpdate& t = config_.learner().target_update();
  if (t.period_case() == proto::TargetUpdate::kEveryEpisodes &&
      episodes_ - episodes_at_target_copy_ >= t.every_episodes()) {
    CopyTargets();
  }
}

StatusOr<std::string> Learner::OnControl(const proto::Control& control) {
  if (Status auth =
          transport::AuthorizeControl(control, options_.control_token);
      !auth.ok()) {
    *options_.log << "xgdrl-learner: refused control command "
                  << control.command() << ": " << auth << std::endl;
    return auth;
  }
  switch (control.command()) {
    case proto::Control::CHECKPOINT:
      if (options_.checkpoint_path.empty()) {
        return FailedPreconditionError("the learner has no checkpoint path");
      }
      XG_RETURN_IF_ERROR(Checkpoint());
      return options_.checkpoint_path;
    case proto::Control::SHUTDOWN:
      shutdown_message_ = true;
      return std::string("shutting down");
    default:
      return InvalidArgumentError("unsupported control command " +
                                  std::to_string(control.command()));
  }
}

void Learner::OnIdle() {
  const Clock::time_point now = Clock::now();
  if (now - last_republish_ >= kRepublishPeriod) {
    last_republish_ = now;
    const Status s = publisher_->Republish();
    if (!s.ok())
      *options_.log << "xgdrl-learner: republish: " << s << std::endl;
  }
  if (metrics_open_ && now - last_flush_ >= kFlushPeriod) {
    last_flush_ = now;
    const Status s = metrics_.Flush();
    if (!s.ok()) *options_.log << "xgdrl-learner: " << s << std::endl;
  }
  const uint32_t period = config_.learner().checkpoint_period_s();
  const uint32_t period_steps = config_.learner().checkpoint_period_steps();
  const bool time_due =
      period > 0 && now - last_checkpoint_ >= std::chrono::seconds(period);
  const bool steps_due =
      period_steps > 0 && step_ - checkpoint_step_ >= period_steps;
  if (!options_.checkpoint_path.empty() && (time_due || steps_due)) {
    const Status s = Checkpoint();
    if (!s.ok())
      *options_.log << "xgdrl-learner: checkpoint: " << s << std::endl;
  }
  if (options_.progress != nullptr &&
      Seconds(now - last_progress_) >= options_.progress_period_s) {
    const double dt = Seconds(now - last_progress_);
    const double rate = (step_ - progress_step_) / dt;
    // Frames served from the decoder's cache since the last line.
    const uint64_t hits = decoder_->cache_hits();
    const uint64_t misses = decoder_->cache_misses();
    const uint64_t seen = hits + misses - progress_hits_ - progress_misses_;
    const int hit_percent =
        seen == 0 ? 0 : static_cast<int>(100 * (hits - progress_hits_) / seen);
    progress_hits_ = hits;
    progress_misses_ = misses;
    *options_.progress << "xgdrl-learner: step " << step_ << ", " << rate
                       << " updates/s, " << episodes_ << " episodes, "
                       << env_frames_ << " env frames, weights v"
                       << weights_version_ << ", replay size " << table_size_
                       << ", decoder cache hits " << hit_percent << "%";
    if (config_.learner().learning_rate_final() > 0) {
      *options_.progress << ", learning rate "
                         << core_->q_trainer().adam().config().learning_rate;
    }
    *options_.progress << std::endl;
    WriteStatus("running", rate);
    last_progress_ = now;
    progress_step_ = step_;
  }
}

void Learner::WriteStatus(const char* state, double updates_per_s) {
  if (options_.status_file.empty()) return;
  std::ostringstream rate;
  rate << updates_per_s;
  const Status s =
      WriteStatusFile(options_.status_file,
                      {{"state", state},
                       {"pid", std::to_string(::getpid())},
                       {"weights", weights_endpoint()},
                       {"stats", stats_endpoint()},
                       {"step", std::to_string(step_)},
                       {"updates_per_s", rate.str()},
                       {"episodes", std::to_string(episodes_)},
                       {"env_frames", std::to_string(env_frames_)},
                       {"weights_version", std::to_string(weights_version_)},
                       {"replay_size", std::to_string(table_size_)}});
  if (!s.ok())
    *options_.log << "xgdrl-learner: status file: " << s << std::endl;
}

Status Learner::Broadcast() {
  ++weights_version_;
  broadcast_step_ = step_;
  last_republish_ = Clock::now();
  return publisher_->Publish(weights_version_, step_, env_frames_, core_.get(),
                             q_ensemble_);
}

Status Learner::Checkpoint() {
  last_checkpoint_ = Clock::now();
  checkpoint_step_ = step_;
  proto::LearnerCheckpointHeader h;
  h.set_learner_step(step_);
  h.set_weights_version(weights_version_);
  h.set_episodes(episodes_);
  h.set_episodes_at_target_copy(episodes_at_target_copy_);
  h.set_step_at_target_copy(step_at_target_copy_);
  h.set_target_copies(target_copies_);
  h.set_wall_time_s(WallTime());
  h.set_samples(samples_);
  h.set_env_frames(env_frames_);
  *h.mutable_run_config() = config_;
  if (metrics_open_) XG_RETURN_IF_ERROR(metrics_.Flush());
  return SaveLearnerCheckpoint(options_.checkpoint_path, h, core_.get(),
                               q_ensemble_);
}

Status Learner::RequestSample(uint64_t* request_id) {
  proto::Envelope request;
  proto::SampleRequest* sample = request.mutable_sample_request();
  sample->set_batch_size(request_items_);
  sample->set_timeout_ms(config_.learner().sample_timeout_ms());
  return replay_->Send(std::move(request), request_id);
}

StatusOr<proto::Envelope> Learner::ObtainBatch(uint64_t* request_id) {
  const milliseconds timeout =
      milliseconds(config_.learner().sample_timeout_ms()) + kReplyMargin;
  milliseconds backoff = kMinBackoff;
  while (true) {
    StatusOr<proto::Envelope> reply = replay_->Await(*request_id, timeout);
    if (reply.ok() && reply->has_sample_batch()) return reply;
    if (!reply.ok() && reply.status().code() == StatusCode::kCancelled) {
      return reply.status();
    }
    bool reconnect = false;
    if (reply.ok()) {
      const Status error =
          reply->has_error()
              ? transport::StatusFromErrorReply(reply->error())
              : InternalError("unexpected reply body " +
                              std::to_string(reply->body_case()));
      if (error.code() == StatusCode::kDeadlineExceeded) {
        // The rate limiter or min size held the request: ask again at once.
        const Clock::time_point now = Clock::now();
        if (now - last_wait_log_ >= kWaitLogPeriod) {
          last_wait_log_ = now;
          *options_.log << "xgdrl-learner: waiting for the replay: " << error
                        << std::endl;
        }
        backoff = kMinBackoff;
      } else {
        *options_.log << "xgdrl-learner: sample request failed: " << error
                      << "; retrying in " << backoff.count() << " ms"
                      << std::endl;
        replay_->Wait(backoff);
        backoff = std::min(backoff * 2, kMaxBackoff);
      }
    } else {
      *options_.log << "xgdrl-learner: " << reply.status()
                    << "; reconnecting in " << backoff.count() << " ms"
                    << std::endl;
      reconnect = true;
    }
    if (reconnect) {
      replay_->Wait(backoff);
      backoff = std::min(backoff * 2, kMaxBackoff);
      XG_RETURN_IF_ERROR(replay_->Reset());
    }
    if (Stopping()) return CancelledError("shutdown requested");
    const Status sent = RequestSample(request_id);
    if (!sent.ok()) {
      *options_.log << "xgdrl-learner: cannot send a sample request: " << sent
                    << std::endl;
    }
  }
}

Status Learner::Update(const StatusOr<const DecodedBatch*>& decoded) {
  if (!decoded.ok()) {
    *options_.log << "xgdrl-learner: dropped a bad sample batch: "
                  << decoded.status() << std::endl;
    return Status::Ok();
  }
  const DecodedBatch& batch = **decoded;
  table_size_ = batch.table_size;
  const int n = batch.scalars.n();
  const int q_count = std::min<int>(n, config_.learner().batch_size());
  const bool own = (core_->has_p() || core_->has_s()) &&
                   config_.learner().p_own_batch() && n >= 2 * q_count;
  const int p_begin = own ? q_count : 0;
  if (config_.learner().learning_rate_final() > 0) {
    core_->SetLearningRate(ScheduledLearningRate(
        config_.learner(),
        BudgetProgress(config_.learner(), env_frames_, WallTime())));
  }
  StatusOr<UpdateCore::Result> r =
      core_->Step(batch, q_count, p_begin, q_count, &td_);
  if (!r.ok()) {
    *options_.log << "xgdrl-learner: update rejected: " << r.status()
                  << std::endl;
    return Status::Ok();
  }
  ++step_;
  samples_ += n;
  if (!q_ensemble_.empty()) {
    // The members stay as they were: the ensemble is not this policy now.
    *options_.log << "xgdrl-learner: the checkpoint's Q ensemble is dropped "
                     "(its first network trains)"
                  << std::endl;
    q_ensemble_.clear();
  }
  if (prioritized_) {
    proto::Envelope request;
    proto::PriorityUpdate* update = request.mutable_priority_update();
    const float eps = static_cast<float>(config_.learner().priority_epsilon());
    for (int i = 0; i < q_count; ++i) {
      update->add_keys(batch.scalars.keys[i]);
      update->add_priorities(std::fabs(td_[i]) + eps);
    }
    uint64_t id = 0;
    const Status sent = replay_->Send(std::move(request), &id);
    if (!sent.ok()) {
      *options_.log << "xgdrl-learner: priority update not sent: " << sent
                    << std::endl;
    }
  }
  if (metrics_open_) {
    XG_RETURN_IF_ERROR(metrics_.WriteLosses(
        step_, r->q_loss,
        core_->has_p() ? std::optional<float>(r->p_loss) : std::nullopt,
        core_->has_s() ? std::optional<float>(r->s_loss) : std::nullopt,
        r->mean_abs_td, batch.table_size, WallTime()));
  }
  const proto::TargetUpdate& t = config_.learner().target_update();
  if (t.period_case() == proto::TargetUpdate::kEverySteps &&
      step_ - step_at_target_copy_ >= t.every_steps()) {
    CopyTargets();
  } else if (t.period_case() == proto::TargetUpdate::kPolyakTau) {
    core_->SoftUpdateTargets(static_cast<float>(t.polyak_tau()));
  }
  if (step_ % config_.learner().weights_broadcast_period() == 0) {
    XG_RETURN_IF_ERROR(Broadcast());
  }
  return Status::Ok();
}

Status Learner::Run(const std::function<bool()>& should_stop) {
  should_stop_ = should_stop;
  start_ = Clock::now();
  last_checkpoint_ = last_flush_ = last_progress_ = start_;
  run_start_step_ = progress_step_ = checkpoint_step_ = step_;
  XG_RETURN_IF_ERROR(Broadcast());  // actors get weights before any update
  WriteStatus("running", 0);
  const uint64_t max_updates = config_.learner().max_updates();
  auto done = [&] {
    return Stopping() || (max_updates > 0 && step_ >= max_updates) ||
           BudgetReached();
  };
  // While update k trains, the batch for k + 1 decodes (AsyncDecoder) and
  // the one for k + 2 is already requested: that sample misses the
  // priorities of updates k and k + 1 (one update more than a loop without
  // the decode thread), as with any asynchronous sampler (Ape-X).
  auto more = [&](uint64_t updates_started) {
    return max_updates == 0 || updates_started < max_updates;
  };
  uint64_t request_id = 0;
  Status fetch_status = Status::Ok();
  // Fetches the batch of request_id, requests the one after it (unless the
  // update budget is spent) and starts its decode. False on shutdown or a
  // lost replay (fetch_status set for the latter).
  auto fetch = [&](uint64_t updates_started) {
    StatusOr<proto::Envelope> reply = ObtainBatch(&request_id);
    if (!reply.ok()) {
      if (reply.status().code() != StatusCode::kCancelled) {
        fetch_status = reply.status();
      }
      return false;
    }
    if (more(updates_started + 1)) {
      const Status sent = RequestSample(&request_id);  // prefetch
      if (!sent.ok()) *options_.log << "xgdrl-learner: " << sent << std::endl;
    }
    decoder_->Start(std::move(*reply->mutable_sample_batch()));
    return true;
  };
  bool decoding = false;  // a batch is being decoded for the next update
  if (!done()) {
    const Status sent = RequestSample(&request_id);
    if (!sent.ok()) *options_.log << "xgdrl-learner: " << sent << std::endl;
    decoding = fetch(step_);
  }
  Status loop_status = Status::Ok();
  while (decoding && !done()) {
    const StatusOr<const DecodedBatch*> decoded = decoder_->Finish();
    decoding = more(step_ + 1) && fetch(step_ + 1);
    loop_status = Update(decoded);
    if (!loop_status.ok()) break;
    OnIdle();
  }
  if (decoding) (void)decoder_->Finish();  // let the last decode end
  if (loop_status.ok()) loop_status = fetch_status;
  if (broadcast_step_ != step_) XG_RETURN_IF_ERROR(Broadcast());  // final
  if (!options_.checkpoint_path.empty()) XG_RETURN_IF_ERROR(Checkpoint());
  if (metrics_open_) XG_RETURN_IF_ERROR(metrics_.Flush());
  WriteStatus("stopped", updates_per_second());
  return loop_status;
}

}  // namespace xgdrl::learner
