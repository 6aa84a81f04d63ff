// Test helper: watches a client socket's connection events, so a test can
// wait for "the handshake with the server failed" (a refused CURVE peer)
// instead of sleeping, and then assert that nothing was delivered.
#ifndef XGDRL_TESTS_UTIL_HANDSHAKE_MONITOR_H_
#define XGDRL_TESTS_UTIL_HANDSHAKE_MONITOR_H_

#include <zmq.h>

#include <chrono>
#include <cstdint>
#include <cstring>
#include <string>
#include <zmq.hpp>

namespace xgdrl::testing {

class HandshakeMonitor {
 public:
  // Call before the socket connects. `name` makes the inproc address unique.
  HandshakeMonitor(zmq::context_t& context, zmq::socket_t& socket,
                   const std::string& name)
      : address_("inproc://monitor-" + name), pair_(context, ZMQ_PAIR) {
    const int events =
        ZMQ_EVENT_HANDSHAKE_SUCCEEDED | ZMQ_EVENT_HANDSHAKE_FAILED_NO_DETAIL |
        ZMQ_EVENT_HANDSHAKE_FAILED_PROTOCOL | ZMQ_EVENT_HANDSHAKE_FAILED_AUTH;
    if (zmq_socket_monitor(socket.handle(), address_.c_str(), events) != 0) {
      throw zmq::error_t();
    }
    pair_.set(zmq::sockopt::linger, 0);
    pair_.connect(address_);
  }

  // Waits at most `timeout` for the next handshake event: +1 succeeded,
  // -1 failed, 0 nothing came.
  int Next(std::chrono::milliseconds timeout) {
    const auto end = std::chrono::steady_clock::now() + timeout;
    while (std::chrono::steady_clock::now() < end) {
      zmq::pollitem_t item = {pair_.handle(), 0, ZMQ_POLLIN, 0};
      const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(
          end - std::chrono::steady_clock::now());
      if (zmq::poll(&item, 1, left) == 0) continue;
      zmq::message_t event, address;
      if (!pair_.recv(event, zmq::recv_flags::none)) continue;
      if (event.more()) (void)pair_.recv(address, zmq::recv_flags::none);
      uint16_t id = 0;
      if (event.size() >= 2) std::memcpy(&id, event.data(), 2);
      return id == ZMQ_EVENT_HANDSHAKE_SUCCEEDED ? 1 : -1;
    }
    return 0;
  }

 private:
  std::string address_;
  zmq::socket_t pair_;
};

}  // namespace xgdrl::testing

#endif  // XGDRL_TESTS_UTIL_HANDSHAKE_MONITOR_H_
