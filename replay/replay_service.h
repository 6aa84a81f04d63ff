// The replay server's network adapter (Reverb's service layer): a ROUTER
// socket that turns wire envelopes into Table calls and replies
// (proto/wire.proto lists the request/reply pairs).
//
// - Inserts the rate limiter holds get RETRY_LATER at once (no chunk is
//   buffered); sample requests it holds are queued (at most
//   max_pending_sample_requests) and answered when allowed or with
//   DEADLINE_EXCEEDED at their timeout.
// - Malformed, oversized or wrong-version messages are answered with an
//   ErrorReply and logged; the loop keeps serving.
// - With a chunk log (set_chunk_log), a stored chunk is logged before it is
//   acknowledged, so a kill -9 loses no acknowledged transition.
// - CHECKPOINT writes the table (the loop waits meanwhile, as Reverb blocks
//   during checkpoints); SHUTDOWN makes Run return. Both need the run's
//   control token (transport/control_auth.h): without one configured they
//   are refused, as is a wrong one, with PERMISSION_DENIED.
//
// Single-threaded: Run/ServeOnce and everything else on one thread. The
// Table and Context are borrowed and must outlive the service.
#ifndef XGDRL_REPLAY_REPLAY_SERVICE_H_
#define XGDRL_REPLAY_REPLAY_SERVICE_H_

#include <chrono>
#include <deque>
#include <functional>
#include <memory>
#include <ostream>
#include <string>

#include "common/status.h"
#include "proto/config.pb.h"
#include "proto/wire.pb.h"
#include "replay/chunk_log.h"
#include "replay/table.h"
#include "transport/socket.h"

namespace xgdrl::replay {

class ReplayService {
 public:
  // Binds `endpoint` ("tcp://127.0.0.1:*" picks a free port). `log` receives
  // one line per rejected message (not owned; must outlive the service).
  // `control_token`: the run's token (transport::LoadControlToken); empty:
  // CHECKPOINT and SHUTDOWN messages are refused.
  static StatusOr<std::unique_ptr<ReplayService>> Create(
      const proto::ReplayConfig& config, const std::string& endpoint,
      Table* table, transport::Context* context, std::ostream* log,
      const std::string& control_token = "");

  // The bound endpoint with its resolved port.
  const std::string& endpoint() const { return endpoint_; }

  // Optional, before Run: every STORED chunk is appended to `log` before
  // its ack, the log is synced every second, and emptied after each
  // checkpoint to the configured path (periodic: replay.checkpoint_period_s,
  // or a CHECKPOINT message). Borrowed; must outlive the service.
  void set_chunk_log(ChunkLog* log) { chunk_log_ = log; }

  // Serves until should_stop() is true (checked at least every 50 ms) or a
  // SHUTDOWN control message arrives. Returns OK, or the socket error that
  // stopped it.
  Status Run(const std::function<bool()>& should_stop);
  // One iteration: waits at most max_wait for a message, handles what
  // arrived, answers or expires held sample requests.
  Status ServeOnce(std::chrono::milliseconds max_wait);
  // After Run, on a stop by signal: keeps serving until no message came for
  // `quiet`, for at most `limit`. Under a scheduler's scancel every process
  // of the job gets SIGTERM at once; the actors then flush their last
  // chunks, and this lets them be stored and acknowledged rather than lost.
  // Returns at once when nothing arrives (a cluster script stops the actors
  // first).
  Status Drain(std::chrono::milliseconds quiet,
               std::chrono::milliseconds limit);

  bool shutdown_requested() const { return shutdown_requested_; }
  uint64_t rejected_messages() const { return rejected_; }

 private:
  using Clock = std::chrono::steady_clock;
  struct PendingSample {
    std::string identity;
    uint64_t request_id;
    uint32_t batch_size;
    Clock::time_point deadline;
  };

  ReplayService(const proto::ReplayConfig& config, transport::Socket socket,
                Table* table, std::ostream* log, std::string control_token);
  void Handle(const transport::RoutedMessage& message);
  proto::Envelope Dispatch(const std::string& identity,
                           const proto::Envelope& request, bool* deferred);
  void Reply(const std::string& identity, proto::Envelope reply);
  void Reject(const std::string& identity, uint64_t request_id,
              const Status& status);
  void ServePendingSamples();
  // Table checkpoint to `path`; empties the chunk log when `path` is the
  // configured checkpoint (the one a restart restores).
  Status Checkpoint(const std::string& path);
  void PeriodicWork();  // log sync, periodic checkpoint

  proto::ReplayConfig config_;
  std::string control_token_;
  transport::Socket socket_;
  Table* table_;
  std::ostream* log_;
  std::string endpoint_;
  std::deque<PendingSample> pending_;
  ChunkLog* chunk_log_ = nullptr;
  Clock::time_point last_sync_ = Clock::now();
  Clock::time_point last_checkpoint_ = Clock::now();
  uint64_t chunk_log_errors_ = 0;
  bool shutdown_requested_ = false;
  uint64_t rejected_ = 0;
  uint64_t received_ = 0;  // messages handled (Drain watches it)
  uint64_t retry_later_ = 0;
};

}  // namespace xgdrl::replay

#endif  // XGDRL_REPLAY_REPLAY_SERVICE_H_
