#include "transport/zap_handler.h"

#include <zmq.h>

#include <chrono>

namespace xgdrl::transport {
namespace {

constexpr char kZapEndpoint[] = "inproc://zeromq.zap.01";
constexpr auto kStopCheck = std::chrono::milliseconds(100);

std::string Z85(const zmq::message_t& key) {
  if (key.size() != 32) return "";
  char text[41];
  if (zmq_z85_encode(text, static_cast<const uint8_t*>(key.data()), 32) ==
      nullptr) {
    return "";
  }
  return text;
}

}  // namespace

StatusOr<std::unique_ptr<ZapHandler>> ZapHandler::Start(
    zmq::context_t* context, std::set<std::string> authorized, LogSink* log) {
  std::unique_ptr<ZapHandler> handler(
      new ZapHandler(std::move(authorized), log));
  // Bound here, before any server socket can start a handshake; the thread
  // is the socket's only user from then on.
  try {
    zmq::socket_t socket(*context, zmq::socket_type::rep);
    socket.set(zmq::sockopt::linger, 0);
    socket.bind(kZapEndpoint);
    ZapHandler* self = handler.get();
    handler->thread_ = std::thread(
        [self, s = std::move(socket)]() mutable { self->Loop(std::move(s)); });
  } catch (const zmq::error_t& e) {
    return InternalError(std::string("ZAP handler: bind ") + kZapEndpoint +
                         ": " + e.what());
  }
  return handler;
}

ZapHandler::~ZapHandler() {
  stop_ = true;
  if (thread_.joinable()) thread_.join();
}

void ZapHandler::Loop(zmq::socket_t socket) {
  while (!stop_) {
    try {
      zmq::pollitem_t item = {socket.handle(), 0, ZMQ_POLLIN, 0};
      if (zmq::poll(&item, 1, kStopCheck) == 0) continue;
      std::vector<zmq::message_t> request;
      do {
        zmq::message_t frame;
        if (!socket.recv(frame, zmq::recv_flags::dontwait)) break;
        if (request.size() < 16) request.push_back(std::move(frame));
      } while (socket.get(zmq::sockopt::rcvmore));
      const std::vector<std::string> reply = Decide(request);
      for (size_t i = 0; i < reply.size(); ++i) {
        socket.send(zmq::buffer(reply[i]), i + 1 < reply.size()
                                               ? zmq::send_flags::sndmore
                                               : zmq::send_flags::none);
      }
    } catch (const zmq::error_t& e) {
      if (e.num() == ETERM) return;
      log_->Line() << "ZAP handler: " << e.what();
    }
  }
}

std::vector<std::string> ZapHandler::Decide(
    const std::vector<zmq::message_t>& request) {
  // version, request id, domain, address, routing id, mechanism, credentials.
  const std::string request_id =
      request.size() > 1 ? request[1].to_string() : "";
  const std::string address = request.size() > 3 ? request[3].to_string() : "";
  const std::string mechanism =
      request.size() > 5 ? request[5].to_string() : "";
  std::string key;
  std::string why;
  if (request.size() < 6 || request[0].to_string() != "1.0") {
    why = "malformed ZAP request";
  } else if (mechanism != "CURVE" || request.size() != 7) {
    why = "mechanism " + mechanism + " (CURVE required)";
  } else {
    key = Z85(request[6]);
    if (authorized_.count(key) == 0) {
      why = "client key " + key + " not in authorized_clients_dir";
    }
  }
  if (why.empty()) {
    ++admitted_;
    return {"1.0", request_id, "200", "OK", key, ""};
  }
  const uint64_t n = ++refused_;
  if (n <= 20 || n % 100 == 0) {
    log_->Line() << "refused a peer from " << address << ": " << why << " ("
                 << n << " refused so far)";
  }
  return {"1.0", request_id, "400", "not authorized", "", ""};
}

}  // namespace xgdrl::transport
