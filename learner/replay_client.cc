#include "learner/replay_client.h"

#include <algorithm>

#include "transport/envelope.h"

namespace xgdrl::learner {

using Clock = std::chrono::steady_clock;
using std::chrono::milliseconds;

StatusOr<std::unique_ptr<ReplayClient>> ReplayClient::Create(
    transport::Context* context, const std::string& endpoint,
    int64_t max_message_bytes, std::ostream* log) {
  std::unique_ptr<ReplayClient> client(
      new ReplayClient(context, endpoint, max_message_bytes, log));
  XG_RETURN_IF_ERROR(client->Reset());
  return client;
}

Status ReplayClient::Reset() {
  socket_.reset();
  transport::SocketOptions options;
  options.max_message_bytes = max_message_bytes_;
  options.send_hwm = 16;
  options.recv_hwm = 16;
  options.send_timeout_ms = 100;
  XG_ASSIGN_OR_RETURN(transport::Socket socket,
                      transport::Socket::Create(
                          context_, transport::SocketKind::kDealer, options));
  XG_RETURN_IF_ERROR(socket.Connect(endpoint_));
  socket_ = std::make_unique<transport::Socket>(std::move(socket));
  return Status::Ok();
}

Status ReplayClient::Send(proto::Envelope request, uint64_t* request_id) {
  *request_id = next_request_id_++;
  request.set_request_id(*request_id);
  return transport::SendEnvelope(socket_.get(), std::move(request));
}

void ReplayClient::AddSideSocket(transport::Socket* socket,
                                 std::function<void()> handler) {
  side_sockets_.push_back(socket);
  side_handlers_.push_back(std::move(handler));
}

Status ReplayClient::PollOnce(milliseconds max_wait, bool* replay_ready) {
  std::vector<transport::Socket*> sockets = {socket_.get()};
  sockets.insert(sockets.end(), side_sockets_.begin(), side_sockets_.end());
  std::vector<bool> ready;
  const Status polled = transport::PollReadable(sockets, max_wait, &ready);
  // A signal interrupts the poll (Cancelled): the caller checks should_stop.
  if (!polled.ok() && polled.code() != StatusCode::kCancelled) return polled;
  *replay_ready = polled.ok() && ready[0];
  for (size_t i = 1; polled.ok() && i < sockets.size(); ++i) {
    if (ready[i]) side_handlers_[i - 1]();
  }
  const Clock::time_point now = Clock::now();
  if (idle_ && now - last_idle_ >= kIdlePeriod) {
    last_idle_ = now;
    idle_();
  }
  return Status::Ok();
}

StatusOr<proto::Envelope> ReplayClient::Await(uint64_t request_id,
                                              milliseconds timeout) {
  const Clock::time_point deadline = Clock::now() + timeout;
  while (true) {
    if (should_stop_ && should_stop_()) {
      return CancelledError("shutdown requested");
    }
    const Clock::time_point now = Clock::now();
    if (now >= deadline) {
      return DeadlineExceededError("no reply from the replay at " + endpoint_ +
                                   " within " +
                                   std::to_string(timeout.count()) + " ms");
    }
    const auto left = std::chrono::duration_cast<milliseconds>(deadline - now) +
                      milliseconds(1);
    bool replay_ready = false;
    XG_RETURN_IF_ERROR(PollOnce(std::min(left, kIdlePeriod), &replay_ready));
    if (!replay_ready) continue;
    // Drain what arrived; keep the first match.
    while (true) {
      StatusOr<proto::Envelope> reply = transport::ReceiveEnvelope(
          socket_.get(), milliseconds(0), max_message_bytes_);
      if (!reply.ok()) {
        if (reply.status().code() == StatusCode::kDeadlineExceeded) break;
        if (reply.status().code() == StatusCode::kInvalidArgument) {
          *log_ << "xgdrl-learner: bad reply from the replay: "
                << reply.status() << std::endl;
          continue;
        }
        return reply.status();
      }
      if (reply->request_id() == request_id) return reply;
      if (reply->has_error()) {
        *log_ << "xgdrl-learner: replay error for request "
              << reply->request_id() << ": "
              << transport::StatusFromErrorReply(reply->error()) << std::endl;
      }
    }
  }
}

void ReplayClient::Wait(milliseconds duration) {
  const Clock::time_point deadline = Clock::now() + duration;
  while (!(should_stop_ && should_stop_())) {
    const Clock::time_point now = Clock::now();
    if (now >= deadline) return;
    const auto left = std::chrono::duration_cast<milliseconds>(deadline - now) +
                      milliseconds(1);
    bool replay_ready = false;
    if (!PollOnce(std::min(left, kIdlePeriod), &replay_ready).ok()) return;
    if (replay_ready) DropStale();
  }
}

void ReplayClient::DropStale() {
  while (true) {
    StatusOr<proto::Envelope> reply = transport::ReceiveEnvelope(
        socket_.get(), milliseconds(0), max_message_bytes_);
    if (!reply.ok()) {
      if (reply.status().code() == StatusCode::kInvalidArgument) continue;
      return;
    }
  }
}

}  // namespace xgdrl::learner
