#include "monitoring/resource_reporter.h"

#include <unistd.h>

#include <cctype>
#include <utility>

#include "proto/explain.pb.h"

namespace xgdrl::monitoring {
namespace {

// gethostname, cut to what the ledger accepts (64 of [A-Za-z0-9._-]).
std::string HostName() {
  char name[256] = {};
  if (::gethostname(name, sizeof(name) - 1) != 0) return "";
  std::string host;
  for (const char* c = name; *c != '\0' && host.size() < 64; ++c) {
    const bool safe = std::isalnum(static_cast<unsigned char>(*c)) ||
                      *c == '.' || *c == '_' || *c == '-';
    host.push_back(safe ? *c : '_');
  }
  return host;
}

}  // namespace

StatusOr<std::unique_ptr<ResourceReporter>> ResourceReporter::Create(
    const ResourceReporterOptions& options) {
  if (options.role.empty()) {
    return InvalidArgumentError("resource reporter: empty role");
  }
  if (!(options.period_s > 0)) {
    return InvalidArgumentError("resource reporter: period_s must be > 0");
  }
  ReportSenderOptions sender_options;
  sender_options.endpoint = options.endpoint;
  sender_options.curve = options.curve;
  sender_options.max_queue = 4;
  XG_ASSIGN_OR_RETURN(std::unique_ptr<ReportSender> sender,
                      ReportSender::Create(sender_options));
  return std::unique_ptr<ResourceReporter>(
      new ResourceReporter(options, std::move(sender)));
}

ResourceReporter::ResourceReporter(const ResourceReporterOptions& options,
                                   std::unique_ptr<ReportSender> sender)
    : options_(options), sender_(std::move(sender)) {}

ResourceReporter::~ResourceReporter() {
  {
    MutexLock lock(&mutex_);
    stop_ = true;
  }
  wake_.SignalAll();
  if (thread_.joinable()) thread_.join();
}

void ResourceReporter::Start() {
  MutexLock lock(&mutex_);
  if (thread_.joinable()) return;
  thread_ = std::thread([this] { Loop(); });
}

proto::ResourceReport ResourceReporter::ToReport(const ResourceUsage& usage,
                                                 const std::string& role,
                                                 uint32_t role_index) {
  proto::ResourceReport report;
  report.set_role(role);
  report.set_role_index(role_index);
  report.set_pid(static_cast<uint32_t>(usage.pid));
  report.set_cpu_percent(usage.cpu_percent);
  report.set_rss_bytes(static_cast<uint64_t>(usage.rss_bytes));
  report.set_peak_rss_bytes(static_cast<uint64_t>(usage.peak_rss_bytes));
  report.set_vms_bytes(static_cast<uint64_t>(usage.vms_bytes));
  report.set_threads(static_cast<uint32_t>(usage.threads));
  report.set_host(HostName());
  return report;
}

Status ResourceReporter::ReportNow() {
  proto::ExplainEnvelope envelope;
  {
    MutexLock lock(&mutex_);
    XG_ASSIGN_OR_RETURN(ResourceUsage usage, sampler_.Sample());
    *envelope.mutable_resource_report() =
        ToReport(usage, options_.role, options_.role_index);
    has_reported_ = true;
    last_ = Clock::now();
    ++reports_;
  }
  sender_->Enqueue(std::move(envelope));
  return Status::Ok();
}

Status ResourceReporter::MaybeReport() {
  {
    MutexLock lock(&mutex_);
    const auto period = std::chrono::duration<double>(options_.period_s);
    if (has_reported_ && Clock::now() - last_ < period) return Status::Ok();
  }
  return ReportNow();
}

uint64_t ResourceReporter::reports() const {
  MutexLock lock(&mutex_);
  return reports_;
}

void ResourceReporter::Loop() {
  const auto period = std::chrono::duration_cast<Clock::duration>(
      std::chrono::duration<double>(options_.period_s));
  for (;;) {
    // A failed /proc read is retried at the next period; the process keeps
    // running either way.
    (void)ReportNow();
    MutexLock lock(&mutex_);
    const Clock::time_point next = Clock::now() + period;
    while (!stop_ && Clock::now() < next) {
      wake_.WaitFor(&mutex_, next - Clock::now());
    }
    if (stop_) return;
  }
}

StatusOr<std::unique_ptr<ResourceReporter>> StartClusterReporter(
    const proto::RunConfig& config, const transport::Context& context,
    const std::string& role, uint32_t role_index) {
  if (config.endpoints().explainer().empty()) {
    return std::unique_ptr<ResourceReporter>();
  }
  ResourceReporterOptions options;
  options.endpoint = config.endpoints().explainer();
  options.role = role;
  options.role_index = role_index;
  const double period = config.actor().resource_report_period_s();
  options.period_s = period > 0 ? period : 10;
  if (context.curve() != nullptr) options.curve = *context.curve();
  XG_ASSIGN_OR_RETURN(std::unique_ptr<ResourceReporter> reporter,
                      ResourceReporter::Create(options));
  reporter->Start();
  return reporter;
}

}  // namespace xgdrl::monitoring
