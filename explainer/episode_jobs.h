// EpisodeJobs: the explainer's one worker thread for requests that replay an
// episode (snapshot states, all ground truth). It owns an EpisodeWorker
// (made and destroyed on its thread: the worker's envs hold OSMesa
// contexts) and a bounded queue; each answer comes back to the serving
// thread as a [client identity, encoded ExplainEnvelope] message on an
// inproc PULL socket (answers()), which the serving thread polls beside its
// ROUTER, so a finished job is forwarded at once and a long Monte-Carlo run
// never delays the cheap requests.
//
// Thread safety: Enqueue and answers() from the serving thread only; the
// worker thread is internal. Destruction cancels a running ground truth
// (its rollouts stop within one agent step) and joins the thread.
#ifndef XGDRL_EXPLAINER_EPISODE_JOBS_H_
#define XGDRL_EXPLAINER_EPISODE_JOBS_H_

#include <atomic>
#include <cstddef>
#include <deque>
#include <memory>
#include <optional>
#include <string>
#include <thread>

#include "common/log_sink.h"
#include "common/mutex.h"
#include "common/status.h"
#include "explainer/explainer_core.h"
#include "transport/socket.h"

namespace xgdrl::explainer {

class EpisodeJobs {
 public:
  static constexpr size_t kMaxQueuedJobs = 4;

  // Binds the answer socket and starts the worker. `core` and `log` are
  // borrowed and must outlive this object; `context` too.
  static StatusOr<std::unique_ptr<EpisodeJobs>> Start(
      ExplainerCore* core, transport::Context* context, LogSink* log);
  ~EpisodeJobs();
  EpisodeJobs(const EpisodeJobs&) = delete;
  EpisodeJobs& operator=(const EpisodeJobs&) = delete;

  // Queues `job` for the client `identity`. Unavailable ("busy") when
  // kMaxQueuedJobs wait already.
  Status Enqueue(std::string identity, EpisodeJob job);

  // The PULL end of the answers: 2-frame messages [identity, payload].
  transport::Socket* answers() { return &*answers_; }

 private:
  struct Queued {
    std::string identity;  // the client's ROUTER identity
    EpisodeJob job;
  };
  EpisodeJobs(ExplainerCore* core, transport::Context* context, LogSink* log);
  void WorkerLoop();

  ExplainerCore* const core_;
  transport::Context* const context_;
  LogSink* const log_;
  std::optional<transport::Socket> answers_;
  std::string answers_endpoint_;
  Mutex mutex_;
  CondVar cv_;
  std::deque<Queued> queue_ XG_GUARDED_BY(mutex_);
  bool stop_ XG_GUARDED_BY(mutex_) = false;
  std::atomic<bool> cancel_{false};  // set once, at destruction
  std::thread thread_;
};

}  // namespace xgdrl::explainer

#endif  // XGDRL_EXPLAINER_EPISODE_JOBS_H_
