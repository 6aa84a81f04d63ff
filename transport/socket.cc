#include "transport/socket.h"

#include <cerrno>
#include <iostream>

namespace xgdrl::transport {
namespace {

zmq::socket_type ZmqType(SocketKind kind) {
  switch (kind) {
    case SocketKind::kRouter:
      return zmq::socket_type::router;
    case SocketKind::kDealer:
      return zmq::socket_type::dealer;
    case SocketKind::kPub:
      return zmq::socket_type::pub;
    case SocketKind::kSub:
      return zmq::socket_type::sub;
    case SocketKind::kPush:
      return zmq::socket_type::push;
    case SocketKind::kPull:
      return zmq::socket_type::pull;
  }
  XG_CHECK(false) << "unknown socket kind";
  return zmq::socket_type::pair;
}

}  // namespace

const char* SocketKindName(SocketKind kind) {
  switch (kind) {
    case SocketKind::kRouter:
      return "ROUTER";
    case SocketKind::kDealer:
      return "DEALER";
    case SocketKind::kPub:
      return "PUB";
    case SocketKind::kSub:
      return "SUB";
    case SocketKind::kPush:
      return "PUSH";
    case SocketKind::kPull:
      return "PULL";
  }
  return "?";
}

std::string PeerAddress(const zmq::message_t& frame) {
  const char* value = zmq_msg_gets(frame.handle(), "Peer-Address");
  return value == nullptr ? "" : value;
}

Status StatusFromZmqError(const zmq::error_t& error, const std::string& what) {
  std::string message = what + ": " + error.what();
  switch (error.num()) {
    case ETERM:
      return CancelledError(message + " (context terminated)");
    case EINTR:
      return CancelledError(message + " (interrupted)");
    case EAGAIN:
      return UnavailableError(message + " (would block)");
    case EHOSTUNREACH:
      return UnavailableError(message + " (peer unknown)");
    default:
      return UnavailableError(message);
  }
}

StatusOr<Socket> Socket::Create(Context* context, SocketKind kind,
                                const SocketOptions& options) {
  try {
    zmq::socket_t socket(context->zmq(), ZmqType(kind));
    socket.set(zmq::sockopt::linger, 0);
    socket.set(zmq::sockopt::sndhwm, options.send_hwm);
    socket.set(zmq::sockopt::rcvhwm, options.recv_hwm);
    socket.set(zmq::sockopt::maxmsgsize, options.max_message_bytes);
    socket.set(zmq::sockopt::sndtimeo, options.send_timeout_ms);
    if (kind == SocketKind::kRouter && options.router_mandatory) {
      socket.set(zmq::sockopt::router_mandatory, true);
    }
    if (options.conflate) socket.set(zmq::sockopt::conflate, true);
    if (kind == SocketKind::kSub) {
      socket.set(zmq::sockopt::subscribe, options.subscribe);
    }
    if (!options.routing_id.empty()) {
      socket.set(zmq::sockopt::routing_id, options.routing_id);
    }
    return Socket(std::move(socket), kind, context);
  } catch (const zmq::error_t& e) {
    return StatusFromZmqError(e, std::string("create ") + SocketKindName(kind));
  }
}

Context::Context(int io_threads) : context_(io_threads) {}

Context::~Context() = default;

Status Context::UseCurve(CurveSettings settings) {
  if (curve_) return FailedPreconditionError("CURVE is already configured");
  curve_ = std::move(settings);
  return Status::Ok();
}

Status Context::StartZapHandler() {
  MutexLock lock(&zap_mu_);
  if (zap_ != nullptr) return Status::Ok();
  zap_log_ = std::make_unique<LogSink>(
      &std::cerr, std::string(program_invocation_short_name) + ": ");
  XG_ASSIGN_OR_RETURN(
      zap_, ZapHandler::Start(&context_, curve_->authorized, zap_log_.get()));
  return Status::Ok();
}

uint64_t Context::curve_refusals() const {
  MutexLock lock(&zap_mu_);
  return zap_ ? zap_->refused() : 0;
}

Status ConfigureContext(const proto::Endpoints& endpoints, Context* context) {
  context->set_allow_insecure(endpoints.allow_insecure());
  XG_ASSIGN_OR_RETURN(std::optional<CurveSettings> curve,
                      LoadCurveSettings(endpoints.curve()));
  if (curve) XG_RETURN_IF_ERROR(context->UseCurve(std::move(*curve)));
  return Status::Ok();
}

namespace {
bool IsInproc(const std::string& endpoint) {
  return endpoint.rfind("inproc://", 0) == 0;
}
// The transports another host can reach (an unknown one is libzmq's error).
bool IsNetworkTransport(const std::string& endpoint) {
  for (const char* scheme : {"tcp://", "ws://", "wss://", "udp://", "pgm://",
                             "epgm://", "norm://", "tipc://", "vmci://"}) {
    if (endpoint.rfind(scheme, 0) == 0) return true;
  }
  return false;
}
}  // namespace

Status Socket::Bind(const std::string& endpoint) {
  const CurveSettings* curve = context_->curve();
  if (curve == nullptr && IsNetworkTransport(endpoint) &&
      !IsLoopbackEndpoint(endpoint) && !context_->allow_insecure()) {
    return FailedPreconditionError(
        "refusing to bind " + endpoint +
        " beyond loopback without CURVE: anyone who reaches it could read the "
        "weights or inject data. Set endpoints.curve (xgdrl-keygen; "
        "run_local_cluster.sh --secure), or pass --insecure");
  }
  try {
    if (curve != nullptr && !IsInproc(endpoint)) {
      // Before the bind: no handshake may run without the handler.
      XG_RETURN_IF_ERROR(context_->StartZapHandler());
      socket_.set(zmq::sockopt::curve_server, true);
      socket_.set(zmq::sockopt::curve_secretkey, curve->server.secret_key);
      socket_.set(zmq::sockopt::zap_domain, "xgdrl");
    }
    socket_.bind(endpoint);
    return Status::Ok();
  } catch (const zmq::error_t& e) {
    return StatusFromZmqError(e, "bind " + endpoint);
  }
}

Status Socket::Connect(const std::string& endpoint) {
  const CurveSettings* curve = context_->curve();
  try {
    if (curve != nullptr && !IsInproc(endpoint)) {
      socket_.set(zmq::sockopt::curve_serverkey, curve->server_public_key);
      socket_.set(zmq::sockopt::curve_publickey, curve->client.public_key);
      socket_.set(zmq::sockopt::curve_secretkey, curve->client.secret_key);
    }
    socket_.connect(endpoint);
    return Status::Ok();
  } catch (const zmq::error_t& e) {
    return StatusFromZmqError(e, "connect " + endpoint);
  }
}

StatusOr<std::string> Socket::LastEndpoint() {
  try {
    return socket_.get(zmq::sockopt::last_endpoint);
  } catch (const zmq::error_t& e) {
    return StatusFromZmqError(e, "last_endpoint");
  }
}

Status Socket::Send(std::vector<zmq::message_t> frames) {
  XG_CHECK(!frames.empty()) << "empty message";
  try {
    for (size_t i = 0; i < frames.size(); ++i) {
      const bool last = i + 1 == frames.size();
      auto sent = socket_.send(
          frames[i], last ? zmq::send_flags::none : zmq::send_flags::sndmore);
      // Only the first frame can time out: later frames of a multipart
      // message are queued atomically with it.
      if (!sent) {
        return UnavailableError(std::string(SocketKindName(kind_)) +
                                " send timed out (peer queue full)");
      }
    }
    return Status::Ok();
  } catch (const zmq::error_t& e) {
    return StatusFromZmqError(e, std::string(SocketKindName(kind_)) + " send");
  }
}

Status Socket::Send(const std::string& payload) {
  std::vector<zmq::message_t> frames;
  frames.emplace_back(payload.data(), payload.size());
  return Send(std::move(frames));
}

Status Socket::SendTo(const std::string& identity, const std::string& payload) {
  std::vector<zmq::message_t> frames;
  frames.emplace_back(identity.data(), identity.size());
  frames.emplace_back(payload.data(), payload.size());
  return Send(std::move(frames));
}

StatusOr<std::vector<zmq::message_t>> Socket::ReceiveReady() {
  std::vector<zmq::message_t> frames;
  bool too_many = false;
  try {
    do {
      zmq::message_t frame;
      auto got = socket_.recv(frame, zmq::recv_flags::dontwait);
      if (!got) break;  // parts of one message arrive together
      if (frames.size() < kMaxFrames) {
        frames.push_back(std::move(frame));
      } else {
        too_many = true;
      }
    } while (socket_.get(zmq::sockopt::rcvmore));
  } catch (const zmq::error_t& e) {
    return StatusFromZmqError(e, std::string(SocketKindName(kind_)) + " recv");
  }
  if (frames.empty()) return DeadlineExceededError("no message");
  if (too_many) {
    return InvalidArgumentError("message has more than " +
                                std::to_string(kMaxFrames) + " frames");
  }
  return frames;
}

StatusOr<std::vector<zmq::message_t>> Socket::Receive(
    std::chrono::milliseconds timeout) {
  std::vector<bool> ready;
  XG_RETURN_IF_ERROR(PollReadable({this}, timeout, &ready));
  if (!ready[0]) {
    return DeadlineExceededError(std::string(SocketKindName(kind_)) +
                                 ": nothing received within " +
                                 std::to_string(timeout.count()) + " ms");
  }
  return ReceiveReady();
}

StatusOr<RoutedMessage> Socket::ReceiveRouted(
    std::chrono::milliseconds timeout) {
  XG_CHECK(kind_ == SocketKind::kRouter) << "ReceiveRouted on a non-ROUTER";
  XG_ASSIGN_OR_RETURN(std::vector<zmq::message_t> frames, Receive(timeout));
  RoutedMessage routed;
  routed.identity = frames[0].to_string();
  for (size_t i = 1; i < frames.size(); ++i) {
    routed.frames.push_back(std::move(frames[i]));
  }
  return routed;
}

Status PollReadable(const std::vector<Socket*>& sockets,
                    std::chrono::milliseconds timeout,
                    std::vector<bool>* ready) {
  std::vector<zmq::pollitem_t> items;
  for (Socket* s : sockets) {
    items.push_back({s->raw().handle(), 0, ZMQ_POLLIN, 0});
  }
  ready->assign(sockets.size(), false);
  try {
    zmq::poll(items.data(), items.size(), timeout);
  } catch (const zmq::error_t& e) {
    return StatusFromZmqError(e, "poll");
  }
  for (size_t i = 0; i < items.size(); ++i) {
    (*ready)[i] = (items[i].revents & ZMQ_POLLIN) != 0;
  }
  return Status::Ok();
}

}  // namespace xgdrl::transport
