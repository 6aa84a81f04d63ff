// The learner's DEALER connection to xgdrl-replay (proto/wire.proto).
//
// Requests carry increasing request_ids; Await(id) returns the reply with
// that id and drops any other reply it meets (late answers to requests that
// timed out, PriorityUpdateAcks nobody waits for; ErrorReplies among them are
// logged). While it waits, Await polls the side sockets registered with
// AddSideSocket and runs their handlers, and calls the idle callback at least
// every kIdlePeriod, so the learner keeps serving its stats ROUTER and
// republishing weights while the replay holds a sample request.
//
// Reset() closes the socket and connects a fresh one: messages queued for a
// dead or restarted replay are discarded instead of piling up (linger 0; a
// request already handed to the network may still arrive, and Await drops
// its late reply by its id).
//
// Blocking: Await blocks at most its timeout (plus one handler run).
// Not thread-safe; the Context is borrowed and must outlive the client.
#ifndef XGDRL_LEARNER_REPLAY_CLIENT_H_
#define XGDRL_LEARNER_REPLAY_CLIENT_H_

#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <ostream>
#include <string>
#include <vector>

#include "common/status.h"
#include "proto/wire.pb.h"
#include "transport/socket.h"

namespace xgdrl::learner {

class ReplayClient {
 public:
  static constexpr std::chrono::milliseconds kIdlePeriod{50};

  // Connects (ZeroMQ connects lazily: a replay that is not up yet is fine).
  static StatusOr<std::unique_ptr<ReplayClient>> Create(
      transport::Context* context, const std::string& endpoint,
      int64_t max_message_bytes, std::ostream* log);

  // Sends `request` with a new request_id, returned in *request_id.
  Status Send(proto::Envelope request, uint64_t* request_id);

  // Waits for the reply to request_id. DeadlineExceeded when none came in
  // time, Cancelled when should_stop() became true (checked every
  // kIdlePeriod), Unavailable on a socket error. An ErrorReply is returned
  // as the envelope.
  StatusOr<proto::Envelope> Await(uint64_t request_id,
                                  std::chrono::milliseconds timeout);

  // Drops the socket (and everything queued on it) and reconnects.
  Status Reset();

  void AddSideSocket(transport::Socket* socket, std::function<void()> handler);
  void set_idle(std::function<void()> idle) { idle_ = std::move(idle); }
  void set_should_stop(std::function<bool()> f) { should_stop_ = std::move(f); }

  // Serves the side sockets and the idle callback for `duration` (backoff
  // between retries) or until should_stop().
  void Wait(std::chrono::milliseconds duration);

  const std::string& endpoint() const { return endpoint_; }

 private:
  ReplayClient(transport::Context* context, std::string endpoint,
               int64_t max_message_bytes, std::ostream* log)
      : context_(context),
        endpoint_(std::move(endpoint)),
        max_message_bytes_(max_message_bytes),
        log_(log) {}
  // One poll slice over the replay socket and the side sockets; sets
  // *replay_ready. Runs side handlers and the idle callback.
  Status PollOnce(std::chrono::milliseconds max_wait, bool* replay_ready);
  // Receives and drops every reply already queued (nobody waits for them).
  void DropStale();

  transport::Context* context_;
  std::string endpoint_;
  int64_t max_message_bytes_;
  std::ostream* log_;
  std::unique_ptr<transport::Socket> socket_;
  uint64_t next_request_id_ = 1;
  std::vector<transport::Socket*> side_sockets_;
  std::vector<std::function<void()>> side_handlers_;
  std::function<void()> idle_;
  std::function<bool()> should_stop_;
  std::chrono::steady_clock::time_point last_idle_{};
};

}  // namespace xgdrl::learner

#endif  // XGDRL_LEARNER_REPLAY_CLIENT_H_
