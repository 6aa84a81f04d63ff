#include "monitoring/report_sender.h"

#include <utility>

#include "monitoring/explain_wire.h"

namespace xgdrl::monitoring {

StatusOr<std::unique_ptr<ReportSender>> ReportSender::Create(
    const ReportSenderOptions& options) {
  if (options.endpoint.empty()) {
    return InvalidArgumentError("report sender: empty endpoint");
  }
  if (options.max_queue < 1 || options.send_hwm < 1) {
    return InvalidArgumentError("report sender: queue sizes must be >= 1");
  }
  auto context = std::make_unique<transport::Context>();
  if (options.curve) XG_RETURN_IF_ERROR(context->UseCurve(*options.curve));
  transport::SocketOptions socket_options;
  socket_options.send_hwm = options.send_hwm;
  socket_options.recv_hwm = 1;
  // Never wait for an absent peer: a full pipe is a drop, not a stall.
  socket_options.send_timeout_ms = 0;
  XG_ASSIGN_OR_RETURN(
      transport::Socket socket,
      transport::Socket::Create(context.get(), transport::SocketKind::kDealer,
                                socket_options));
  XG_RETURN_IF_ERROR(socket.Connect(options.endpoint));
  return std::unique_ptr<ReportSender>(
      new ReportSender(options, std::move(context), std::move(socket)));
}

ReportSender::ReportSender(const ReportSenderOptions& options,
                           std::unique_ptr<transport::Context> context,
                           transport::Socket socket)
    : options_(options),
      context_(std::move(context)),
      socket_(std::move(socket)) {
  thread_ = std::thread([this] { Loop(); });
}

ReportSender::~ReportSender() {
  {
    MutexLock lock(&mutex_);
    stop_ = true;
  }
  wake_.Signal();
  thread_.join();
}

bool ReportSender::Enqueue(proto::ExplainEnvelope envelope) {
  auto shared = std::make_shared<proto::ExplainEnvelope>(std::move(envelope));
  return EnqueueBuilder(
      [shared]() -> StatusOr<proto::ExplainEnvelope> { return *shared; });
}

bool ReportSender::EnqueueBuilder(Builder builder) {
  {
    MutexLock lock(&mutex_);
    if (queue_.size() >= options_.max_queue) {
      dropped_.fetch_add(1);
      return false;
    }
    queue_.push_back(std::move(builder));
  }
  wake_.Signal();
  return true;
}

void ReportSender::Loop() {
  for (;;) {
    Builder builder;
    {
      MutexLock lock(&mutex_);
      while (!stop_ && queue_.empty()) wake_.Wait(&mutex_);
      if (stop_) return;
      builder = std::move(queue_.front());
      queue_.pop_front();
    }
    // Building and serialization stay off the caller's thread.
    StatusOr<proto::ExplainEnvelope> envelope = builder();
    if (envelope.ok() &&
        socket_.Send(EncodeExplainEnvelope(std::move(envelope).value())).ok()) {
      sent_.fetch_add(1);
    } else {
      dropped_.fetch_add(1);
    }
  }
}

}  // namespace xgdrl::monitoring
