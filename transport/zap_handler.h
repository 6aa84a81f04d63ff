// A ZAP (ZeroMQ RFC 27) handler: the thread that tells libzmq whether a peer
// completing a CURVE handshake with any server socket of a context may
// connect. Admits exactly the listed client public keys; every other
// mechanism or key is refused, counted and logged (the first 20, then every
// 100th, so a flood cannot fill the log).
//
// One per context (it binds inproc://zeromq.zap.01), started before the
// context's first CURVE bind and stopped before the context is closed.
// Thread-safe: refused() and admitted() may be read from any thread.
#ifndef XGDRL_TRANSPORT_ZAP_HANDLER_H_
#define XGDRL_TRANSPORT_ZAP_HANDLER_H_

#include <atomic>
#include <cstdint>
#include <memory>
#include <set>
#include <string>
#include <thread>
#include <zmq.hpp>

#include "common/log_sink.h"
#include "common/status.h"

namespace xgdrl::transport {

class ZapHandler {
 public:
  // `authorized`: Z85 public keys. `log` is borrowed and outlives the handler.
  // Returns once the handler is bound (Internal if it cannot bind, e.g. a
  // second handler on the same context).
  static StatusOr<std::unique_ptr<ZapHandler>> Start(
      zmq::context_t* context, std::set<std::string> authorized, LogSink* log);
  ~ZapHandler();  // stops and joins the thread
  ZapHandler(const ZapHandler&) = delete;
  ZapHandler& operator=(const ZapHandler&) = delete;

  uint64_t admitted() const { return admitted_.load(); }
  uint64_t refused() const { return refused_.load(); }

 private:
  ZapHandler(std::set<std::string> authorized, LogSink* log)
      : authorized_(std::move(authorized)), log_(log) {}
  void Loop(zmq::socket_t socket);
  // The reply to one request (its frames already received).
  std::vector<std::string> Decide(const std::vector<zmq::message_t>& request);

  const std::set<std::string> authorized_;
  LogSink* const log_;
  std::atomic<bool> stop_{false};
  std::atomic<uint64_t> admitted_{0};
  std::atomic<uint64_t> refused_{0};
  std::thread thread_;
};

}  // namespace xgdrl::transport

#endif  // XGDRL_TRANSPORT_ZAP_HANDLER_H_
