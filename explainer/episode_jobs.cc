#include "explainer/episode_jobs.h"

#include <sstream>
#include <utility>
#include <vector>

#include "explainer/episode_worker.h"
#include "monitoring/explain_wire.h"

namespace xgdrl::explainer {

StatusOr<std::unique_ptr<EpisodeJobs>> EpisodeJobs::Start(
    ExplainerCore* core, transport::Context* context, LogSink* log) {
  std::unique_ptr<EpisodeJobs> jobs(new EpisodeJobs(core, context, log));
  std::ostringstream endpoint;
  endpoint << "inproc://xgdrl-explainer-answers-" << jobs.get();
  jobs->answers_endpoint_ = endpoint.str();
  transport::SocketOptions pull;
  pull.max_message_bytes = -1;  // inproc from our own worker
  XG_ASSIGN_OR_RETURN(
      transport::Socket socket,
      transport::Socket::Create(context, transport::SocketKind::kPull, pull));
  XG_RETURN_IF_ERROR(socket.Bind(jobs->answers_endpoint_));
  jobs->answers_.emplace(std::move(socket));
  EpisodeJobs* self = jobs.get();
  jobs->thread_ = std::thread([self] { self->WorkerLoop(); });
  return jobs;
}

EpisodeJobs::EpisodeJobs(ExplainerCore* core, transport::Context* context,
                         LogSink* log)
    : core_(core), context_(context), log_(log) {}

EpisodeJobs::~EpisodeJobs() {
  cancel_ = true;
  {
    MutexLock lock(&mutex_);
    stop_ = true;
  }
  cv_.SignalAll();
  if (thread_.joinable()) thread_.join();
}

Status EpisodeJobs::Enqueue(std::string identity, EpisodeJob job) {
  {
    MutexLock lock(&mutex_);
    if (queue_.size() >= kMaxQueuedJobs) {
      return UnavailableError(
          "busy: " + std::to_string(queue_.size()) +
          " episode replays / ground-truth runs queued; retry later");
    }
    queue_.push_back({std::move(identity), std::move(job)});
  }
  cv_.Signal();
  return Status::Ok();
}

void EpisodeJobs::WorkerLoop() {
  transport::SocketOptions push;
  push.max_message_bytes = -1;
  push.send_timeout_ms = 1000;
  StatusOr<transport::Socket> out =
      transport::Socket::Create(context_, transport::SocketKind::kPush, push);
  if (out.ok()) {
    Status s = out->Connect(answers_endpoint_);
    if (!s.ok()) out = s;
  }
  if (!out.ok())
    log_->Line() << "worker has no way to answer: " << out.status();
  // Made and destroyed on this thread: its envs hold OSMesa contexts.
  EpisodeWorker worker(core_);
  for (;;) {
    Queued queued;
    {
      MutexLock lock(&mutex_);
      while (!stop_ && queue_.empty()) cv_.Wait(&mutex_);
      if (stop_) return;
      queued = std::move(queue_.front());
      queue_.pop_front();
    }
    if (!out.ok()) continue;  // no way back to the serving thread
    const proto::ExplainEnvelope reply = worker.Answer(queued.job, &cancel_);
    std::vector<zmq::message_t> frames;
    frames.emplace_back(queued.identity.data(), queued.identity.size());
    const std::string payload = monitoring::EncodeExplainEnvelope(reply);
    frames.emplace_back(payload.data(), payload.size());
    Status s = out->Send(std::move(frames));
    if (!s.ok()) log_->Line() << "worker reply lost: " << s;
  }
}

}  // namespace xgdrl::explainer
