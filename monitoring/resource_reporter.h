// ResourceReporter: a process's entry in the cluster's resource ledger.
//
// Samples common/resource_usage.h (CPU % since the previous sample, RSS,
// peak RSS, virtual size, threads of this process) and sends a
// proto::ResourceReport (role, index, pid, figures) to the explainer as a
// one-way message (proto/explain.proto). Delivery goes through a
// ReportSender: never blocks, bounded queue, drops counted when the
// explainer is down.
//
//   XG_ASSIGN_OR_RETURN(auto reporter, ResourceReporter::Create(
//       {.endpoint = config.endpoints().explainer(), .role = "learner"}));
//   reporter->Start();            // background thread, every period_s
//   // or, from a loop:  reporter->MaybeReport();
//
// Thread safety: all methods may be called from any thread (the sampler is
// guarded). The destructor stops the thread.
#ifndef XGDRL_MONITORING_RESOURCE_REPORTER_H_
#define XGDRL_MONITORING_RESOURCE_REPORTER_H_

#include <chrono>
#include <cstdint>
#include <memory>
#include <string>
#include <thread>

#include "common/mutex.h"
#include "common/resource_usage.h"
#include "common/status.h"
#include "monitoring/report_sender.h"
#include "proto/config.pb.h"
#include "proto/wire.pb.h"

namespace xgdrl::monitoring {

struct ResourceReporterOptions {
  std::string endpoint;  // the explainer's ROUTER
  std::string role;      // "actor", "replay", "learner", "explainer"
  uint32_t role_index = 0;
  double period_s = 10;  // Start(): seconds between reports (> 0)
  std::optional<transport::CurveSettings> curve;  // as ReportSenderOptions
};

class ResourceReporter {
 public:
  static StatusOr<std::unique_ptr<ResourceReporter>> Create(
      const ResourceReporterOptions& options);
  ~ResourceReporter();
  ResourceReporter(const ResourceReporter&) = delete;
  ResourceReporter& operator=(const ResourceReporter&) = delete;

  // Starts the background thread: one report now, then every period_s.
  // Idempotent.
  void Start();

  // Samples and enqueues one report now (non-blocking apart from reading
  // /proc). NotFound if /proc cannot be read; false-free otherwise: a full
  // queue is counted in dropped(), not an error.
  Status ReportNow();
  // ReportNow() if period_s passed since the last report (or none yet);
  // otherwise only reads the clock.
  Status MaybeReport();

  // The report a sample turns into (exposed for tests and local logs).
  static proto::ResourceReport ToReport(const ResourceUsage& usage,
                                        const std::string& role,
                                        uint32_t role_index);

  uint64_t reports() const;  // reports built
  uint64_t sent() const { return sender_->sent(); }
  uint64_t dropped() const { return sender_->dropped(); }

 private:
  using Clock = std::chrono::steady_clock;
  ResourceReporter(const ResourceReporterOptions& options,
                   std::unique_ptr<ReportSender> sender);
  void Loop();

  ResourceReporterOptions options_;
  std::unique_ptr<ReportSender> sender_;
  mutable Mutex mutex_;
  CondVar wake_;
  ResourceSampler sampler_ XG_GUARDED_BY(mutex_);
  bool has_reported_ XG_GUARDED_BY(mutex_) = false;
  Clock::time_point last_ XG_GUARDED_BY(mutex_);
  uint64_t reports_ XG_GUARDED_BY(mutex_) = 0;
  bool stop_ XG_GUARDED_BY(mutex_) = false;
  std::thread thread_;
};

// A cluster process's reporter, started: to config.endpoints().explainer()
// every actor.resource_report_period_s seconds (10 when unset). nullptr (and
// OK) when the config names no explainer. Its socket uses the CURVE keys
// of `context` (the process's, configured by transport::ConfigureContext), so
// the key files are read once per process.
StatusOr<std::unique_ptr<ResourceReporter>> StartClusterReporter(
    const proto::RunConfig& config, const transport::Context& context,
    const std::string& role, uint32_t role_index = 0);

}  // namespace xgdrl::monitoring

#endif  // XGDRL_MONITORING_RESOURCE_REPORTER_H_
