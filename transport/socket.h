// RAII ZeroMQ sockets with the project's defaults: linger 0, bounded
// high-water marks, a maximum message size, send timeouts, and receives that
// always take a timeout. zmq::error_t never escapes this module; every
// failure is a Status:
//   Unavailable       peer unroutable, send queue full past the send timeout,
//                     bad endpoint, or any other libzmq error
//   DeadlineExceeded  nothing arrived within the receive timeout
//   Cancelled         the context was terminated or a signal interrupted the
//                     wait (check transport::ShutdownRequested())
//   InvalidArgument   a message with an unexpected number of frames
//
// Thread safety: a Socket is used by one thread at a time (ZeroMQ rule);
// Context is thread-safe. Sockets are move-only and must be destroyed before
// their Context.
#ifndef XGDRL_TRANSPORT_SOCKET_H_
#define XGDRL_TRANSPORT_SOCKET_H_

#include <chrono>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>
#include <zmq.hpp>

#include "common/log_sink.h"
#include "common/mutex.h"
#include "common/status.h"
#include "proto/config.pb.h"
#include "transport/curve.h"
#include "transport/zap_handler.h"

namespace xgdrl::transport {

enum class SocketKind { kRouter, kDealer, kPub, kSub, kPush, kPull };

const char* SocketKindName(SocketKind kind);

struct SocketOptions {
  int send_hwm = 100;  // messages queued per peer pipe
  int recv_hwm = 100;
  // ZMQ_MAXMSGSIZE in bytes: a peer sending a bigger message is disconnected
  // before the message is allocated. -1 means no limit (do not use on servers).
  int64_t max_message_bytes = 64ll << 20;
  // A send that cannot be queued within this time fails with Unavailable.
  int send_timeout_ms = 1000;
  // ROUTER only: sending to an unknown identity is an error, not a drop.
  bool router_mandatory = true;
  // SUB/PULL/DEALER: keep only the newest message (single-frame messages).
  bool conflate = false;
  // SUB only: topic prefix; empty subscribes to everything.
  std::string subscribe;
  // DEALER only: explicit identity; empty lets ZeroMQ choose one.
  std::string routing_id;
};

// Owns a zmq::context_t and the security policy of every socket made on it:
//   - after UseCurve, every tcp/ipc socket speaks CURVE: Bind makes it a
//     server (a ZAP handler admits only the authorised client keys), Connect
//     a client of the servers' key. inproc sockets stay plain.
//   - without CURVE, Bind refuses an address beyond loopback
//     (FailedPrecondition) unless set_allow_insecure(true).
// Configure it before making sockets. Thread-safe once configured.
class Context {
 public:
  explicit Context(int io_threads = 1);
  ~Context();
  Context(const Context&) = delete;
  Context& operator=(const Context&) = delete;
  zmq::context_t& zmq() { return context_; }

  // Error: a second call. The ZAP handler starts with the first CURVE bind
  // (a client-only context has none); refusals are logged to stderr.
  Status UseCurve(CurveSettings settings);
  void set_allow_insecure(bool allow) { allow_insecure_ = allow; }

  const CurveSettings* curve() const { return curve_ ? &*curve_ : nullptr; }
  bool allow_insecure() const { return allow_insecure_; }
  // Peers the ZAP handler refused (0 without CURVE).
  uint64_t curve_refusals() const;

 private:
  friend class Socket;
  Status StartZapHandler();  // idempotent

  zmq::context_t context_;  // declared first: closed after the handler
  std::optional<CurveSettings> curve_;
  bool allow_insecure_ = false;
  mutable Mutex zap_mu_;
  std::unique_ptr<LogSink> zap_log_ XG_GUARDED_BY(zap_mu_);
  std::unique_ptr<ZapHandler> zap_ XG_GUARDED_BY(zap_mu_);
};

// Applies endpoints.curve (files read now) and endpoints.allow_insecure to a
// fresh context. Errors: LoadCurveSettings's and UseCurve's.
Status ConfigureContext(const proto::Endpoints& endpoints, Context* context);

// A message received on a ROUTER: the sender's identity and its frames.
struct RoutedMessage {
  std::string identity;
  std::vector<zmq::message_t> frames;
};

class Socket {
 public:
  // Creates a socket of `kind` on `context` (not owned; must outlive it).
  static StatusOr<Socket> Create(Context* context, SocketKind kind,
                                 const SocketOptions& options = {});

  Socket(Socket&&) = default;
  Socket& operator=(Socket&&) = default;
  Socket(const Socket&) = delete;
  Socket& operator=(const Socket&) = delete;

  SocketKind kind() const { return kind_; }

  // "tcp://127.0.0.1:*" binds an ephemeral port; read it with LastEndpoint().
  // Both apply the context's security policy (see Context).
  Status Bind(const std::string& endpoint);
  Status Connect(const std::string& endpoint);
  // The endpoint last bound or connected, with the resolved port.
  StatusOr<std::string> LastEndpoint();

  // Sends one multipart message. Blocks at most send_timeout_ms.
  Status Send(std::vector<zmq::message_t> frames);
  Status Send(const std::string& payload);  // single frame
  // ROUTER: sends [identity, payload].
  Status SendTo(const std::string& identity, const std::string& payload);

  // Waits at most `timeout` for one multipart message and returns all its
  // frames (at most kMaxFrames; longer messages are drained and rejected).
  StatusOr<std::vector<zmq::message_t>> Receive(
      std::chrono::milliseconds timeout);
  // ROUTER: receives [identity, frames...].
  StatusOr<RoutedMessage> ReceiveRouted(std::chrono::milliseconds timeout);

  // For zmq::poll over several sockets.
  zmq::socket_t& raw() { return socket_; }

  static constexpr size_t kMaxFrames = 8;

 private:
  Socket(zmq::socket_t socket, SocketKind kind, Context* context)
      : socket_(std::move(socket)), kind_(kind), context_(context) {}
  // Receives the frames of a message whose first frame is ready.
  StatusOr<std::vector<zmq::message_t>> ReceiveReady();

  zmq::socket_t socket_;
  SocketKind kind_;
  Context* context_;  // not owned
};

// The address a received frame came from ("10.0.0.2"; ZeroMQ's Peer-Address
// property), or "" when the transport has none (inproc) or it is unknown.
std::string PeerAddress(const zmq::message_t& frame);

// Converts a libzmq exception into a Status (see the table above).
Status StatusFromZmqError(const zmq::error_t& error, const std::string& what);

// Waits until at least one socket is readable or `timeout` passes; sets
// ready[i] for each readable socket. OK with no ready socket on timeout.
Status PollReadable(const std::vector<Socket*>& sockets,
                    std::chrono::milliseconds timeout,
                    std::vector<bool>* ready);

}  // namespace xgdrl::transport

#endif  // XGDRL_TRANSPORT_SOCKET_H_
