#include "explainer/resource_ledger.h"

#include <algorithm>
#include <cctype>
#include <cstdio>
#include <memory>

namespace xgdrl::explainer {
namespace {

// Roles go into a CSV cell unquoted: keep them to a safe alphabet.
bool SafeRole(const std::string& role) {
  if (role.empty() || role.size() > 32) return false;
  for (char c : role) {
    if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '_' ||
          c == '-')) {
      return false;
    }
  }
  return true;
}

}  // namespace

StatusOr<std::unique_ptr<ResourceLedger>> ResourceLedger::Open(
    const std::string& csv_path, size_t max_history) {
  std::unique_ptr<ResourceLedger> ledger(
      new ResourceLedger(csv_path, max_history));
  if (csv_path.empty()) return ledger;
  bool fresh = true;
  {
    std::ifstream existing(csv_path);
    fresh = !existing || existing.peek() == std::ifstream::traits_type::eof();
  }
  ledger->csv_.open(csv_path, std::ios::app);
  if (!ledger->csv_) {
    return UnavailableError("cannot open " + csv_path + " for appending");
  }
  if (fresh) ledger->csv_ << kCsvHeader << "\n" << std::flush;
  return ledger;
}

Status ResourceLedger::Record(const proto::ResourceReport& report,
                              double unix_time_s) {
  if (!SafeRole(report.role())) {
    return InvalidArgumentError(
        "resource report role must be 1..32 of [A-Za-z0-9_-]");
  }
  proto::ResourceRow row;
  row.set_unix_time_s(unix_time_s);
  *row.mutable_report() = report;
  current_[{report.role(), report.role_index(), report.pid()}] = row;
  history_.push_back(row);
  while (history_.size() > max_history_) history_.pop_front();
  ++rows_;
  if (csv_.is_open()) {
    char line[512];
    std::snprintf(line, sizeof(line), "%.3f,%s,%u,%u,%.2f,%llu,%llu,%llu,%u\n",
                  unix_time_s, report.role().c_str(), report.role_index(),
                  report.pid(), report.cpu_percent(),
                  static_cast<unsigned long long>(report.rss_bytes()),
                  static_cast<unsigned long long>(report.peak_rss_bytes()),
                  static_cast<unsigned long long>(report.vms_bytes()),
                  report.threads());
    csv_ << line << std::flush;
    if (!csv_) return UnavailableError("write to " + csv_path_ + " failed");
  }
  return Status::Ok();
}

proto::ResourcesReply ResourceLedger::Reply(bool history,
                                            size_t max_history_rows) const {
  proto::ResourcesReply reply;
  for (const auto& [key, row] : current_) *reply.add_current() = row;
  if (history) {
    const size_t n = std::min(max_history_rows, history_.size());
    for (size_t i = history_.size() - n; i < history_.size(); ++i) {
      *reply.add_history() = history_[i];
    }
  }
  reply.set_csv_path(csv_path_);
  reply.set_rows_total(rows_);
  return reply;
}

}  // namespace xgdrl::explainer
