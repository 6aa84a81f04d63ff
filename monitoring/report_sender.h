// ReportSender: fire-and-forget delivery of one-way explainer messages
// (resource reports, actor states) from any process.
//
// Enqueue() never blocks: it moves the envelope into a bounded queue and
// returns false (counting a drop) when the queue is full. A background
// thread serializes and sends each envelope on its own DEALER socket with a
// zero send timeout, so an explainer that is down, slow or not yet started
// costs the caller nothing: ZeroMQ buffers at most `send_hwm` messages for
// the missing peer, the rest are dropped and counted. Messages are delivered
// in order when the peer is up; there is no acknowledgement.
//
// Thread safety: Enqueue and the counters may be called from any thread.
// The destructor stops and joins the thread (pending messages are dropped).
#ifndef XGDRL_MONITORING_REPORT_SENDER_H_
#define XGDRL_MONITORING_REPORT_SENDER_H_

#include <atomic>
#include <cstdint>
#include <deque>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <thread>

#include "common/mutex.h"
#include "common/status.h"
#include "proto/explain.pb.h"
#include "transport/socket.h"

namespace xgdrl::monitoring {

struct ReportSenderOptions {
  std::string endpoint;   // the explainer's ROUTER, e.g. tcp://127.0.0.1:5553
  size_t max_queue = 16;  // envelopes waiting for the sender thread
  int send_hwm = 8;       // envelopes ZeroMQ holds for an absent peer
  // The cluster's CURVE keys (transport::ConfigureContext's), if it has them.
  std::optional<transport::CurveSettings> curve;
};

class ReportSender {
 public:
  // Connects (asynchronously: the peer may come later) and starts the
  // thread. InvalidArgument/Unavailable for a bad endpoint.
  static StatusOr<std::unique_ptr<ReportSender>> Create(
      const ReportSenderOptions& options);
  ~ReportSender();
  ReportSender(const ReportSender&) = delete;
  ReportSender& operator=(const ReportSender&) = delete;

  // Builds an envelope on the sender thread (e.g. PNG encoding off the
  // caller's loop); an error drops it (counted).
  using Builder = std::function<StatusOr<proto::ExplainEnvelope>()>;

  // Non-blocking; false if the queue was full (the message is dropped).
  bool Enqueue(proto::ExplainEnvelope envelope);
  bool EnqueueBuilder(Builder builder);

  // Handed to ZeroMQ / dropped (queue full or ZeroMQ refused) so far.
  uint64_t sent() const { return sent_.load(); }
  uint64_t dropped() const { return dropped_.load(); }

 private:
  ReportSender(const ReportSenderOptions& options,
               std::unique_ptr<transport::Context> context,
               transport::Socket socket);
  void Loop();

  ReportSenderOptions options_;
  std::unique_ptr<transport::Context> context_;
  transport::Socket socket_;  // used by the thread only
  Mutex mutex_;
  CondVar wake_;
  std::deque<Builder> queue_ XG_GUARDED_BY(mutex_);
  bool stop_ XG_GUARDED_BY(mutex_) = false;
  std::atomic<uint64_t> sent_{0};
  std::atomic<uint64_t> dropped_{0};
  std::thread thread_;
};

}  // namespace xgdrl::monitoring

#endif  // XGDRL_MONITORING_REPORT_SENDER_H_
