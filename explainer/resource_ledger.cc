#include "explainer/resource_ledger.h"

#include <algorithm>
#include <cctype>
#include <cstdio>
#include <cstring>
#include <memory>

#include "common/least_recent.h"

namespace xgdrl::explainer {
namespace {

// Roles go into a CSV cell unquoted: keep them to a safe alphabet.
// Host names and peer addresses go into the CSV unquoted.
bool SafeHost(const std::string& host) {
  if (host.size() > 64) return false;
  for (char c : host) {
    if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '.' || c == '_' ||
          c == '-' || c == ':')) {
      return false;
    }
  }
  return true;
}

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
    const std::string& csv_path, size_t max_history, uint64_t max_csv_bytes) {
  std::unique_ptr<ResourceLedger> ledger(
      new ResourceLedger(csv_path, max_history, max_csv_bytes));
  if (csv_path.empty()) return ledger;
  XG_RETURN_IF_ERROR(ledger->OpenCsv());
  return ledger;
}

Status ResourceLedger::OpenCsv() {
  {
    std::ifstream existing(csv_path_, std::ios::ate | std::ios::binary);
    csv_bytes_ = existing ? static_cast<uint64_t>(existing.tellg()) : 0;
  }
  csv_.open(csv_path_, std::ios::app);
  if (!csv_)
    return UnavailableError("cannot open " + csv_path_ + " for appending");
  if (csv_bytes_ == 0) {
    csv_ << kCsvHeader << "\n" << std::flush;
    csv_bytes_ = std::strlen(kCsvHeader) + 1;
  }
  return Status::Ok();
}

Status ResourceLedger::RotateCsv() {
  csv_.close();
  const std::string old = csv_path_ + ".1";
  if (std::rename(csv_path_.c_str(), old.c_str()) != 0) {
    return UnavailableError("cannot rotate " + csv_path_ + " to " + old);
  }
  return OpenCsv();
}

Status ResourceLedger::Record(const proto::ResourceReport& report,
                              double unix_time_s, const std::string& peer) {
  if (!SafeRole(report.role())) {
    return InvalidArgumentError(
        "resource report role must be 1..32 of [A-Za-z0-9_-]");
  }
  if (!SafeHost(report.host())) {
    return InvalidArgumentError(
        "resource report host must be 0..64 of [A-Za-z0-9._-]");
  }
  proto::ResourceRow row;
  row.set_unix_time_s(unix_time_s);
  *row.mutable_report() = report;
  row.set_peer(SafeHost(peer) ? peer : "?");
  ++rows_;
  const auto key =
      std::make_tuple(report.role(), report.role_index(), report.pid());
  if (current_.size() >= kMaxProcesses && current_.count(key) == 0) {
    EraseLeastRecent(&current_, [](const Current& c) { return c.last_seen; });
  }
  current_[key] = Current{row, rows_};
  history_.push_back(row);
  while (history_.size() > max_history_) history_.pop_front();
  if (csv_.is_open()) {
    char line[512];
    const int n = std::snprintf(
        line, sizeof(line), "%.3f,%s,%u,%u,%.2f,%llu,%llu,%llu,%u,%s,%s\n",
        unix_time_s, report.role().c_str(), report.role_index(), report.pid(),
        report.cpu_percent(),
        static_cast<unsigned long long>(report.rss_bytes()),
        static_cast<unsigned long long>(report.peak_rss_bytes()),
        static_cast<unsigned long long>(report.vms_bytes()), report.threads(),
        report.host().c_str(), row.peer().c_str());
    if (csv_bytes_ + static_cast<uint64_t>(n) > max_csv_bytes_) {
      XG_RETURN_IF_ERROR(RotateCsv());
    }
    csv_ << line << std::flush;
    csv_bytes_ += static_cast<uint64_t>(n);
    if (!csv_) return UnavailableError("write to " + csv_path_ + " failed");
  }
  return Status::Ok();
}

proto::ResourcesReply ResourceLedger::Reply(bool history,
                                            size_t max_history_rows) const {
  proto::ResourcesReply reply;
  for (const auto& [key, current] : current_)
    *reply.add_current() = current.row;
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
