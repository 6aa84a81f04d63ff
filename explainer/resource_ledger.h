// The cluster's resource ledger: every ResourceReport the explainer
// receives becomes one row of `<run_dir>/resources.csv` (appended and
// flushed per row, so a crash loses nothing written) and of an in-memory
// history; the newest row per process (role, index, pid) is "current".
//
// resources.csv columns (header written when the file is new or empty):
//   unix_time_s,role,role_index,pid,cpu_percent,rss_bytes,peak_rss_bytes,
//   vms_bytes,threads,host,peer
// host is what the process says (its gethostname), peer the address its
// report came from (ResourceRow.peer).
// cpu_percent: of one core since the process's previous report (100 = one
// core); memory in bytes; vms is the virtual size (the paper's measure).
//
// Bounded whatever peers send: at most kMaxProcesses current rows (a report
// from a further process forgets the one that reported least recently),
// max_history rows in memory, and resources.csv rotated to resources.csv.1
// when it reaches max_csv_bytes (one old file kept).
//
// Not thread-safe (the explainer's serving thread owns it).
#ifndef XGDRL_EXPLAINER_RESOURCE_LEDGER_H_
#define XGDRL_EXPLAINER_RESOURCE_LEDGER_H_

#include <cstdint>
#include <deque>
#include <fstream>
#include <map>
#include <string>
#include <tuple>

#include "common/status.h"
#include "proto/explain.pb.h"

namespace xgdrl::explainer {

class ResourceLedger {
 public:
  // csv_path empty: memory only. Unavailable if the file cannot be opened.
  static StatusOr<std::unique_ptr<ResourceLedger>> Open(
      const std::string& csv_path, size_t max_history = 10000,
      uint64_t max_csv_bytes = uint64_t{64} << 20);

  static constexpr size_t kMaxProcesses = 1024;

  // InvalidArgument for a report without a role or with an unsafe host
  // (nothing recorded). `peer`: where it came from ("" if not known).
  Status Record(const proto::ResourceReport& report, double unix_time_s,
                const std::string& peer = "");

  // current rows (ordered by role, index, pid), optional history (newest
  // max_history_rows, oldest first), csv path and total count.
  proto::ResourcesReply Reply(bool history, size_t max_history_rows) const;

  const std::string& csv_path() const { return csv_path_; }
  uint64_t rows() const { return rows_; }

  static constexpr const char* kCsvHeader =
      "unix_time_s,role,role_index,pid,cpu_percent,rss_bytes,peak_rss_bytes,"
      "vms_bytes,threads,host,peer";

 private:
  ResourceLedger(std::string csv_path, size_t max_history,
                 uint64_t max_csv_bytes)
      : csv_path_(std::move(csv_path)),
        max_history_(max_history),
        max_csv_bytes_(max_csv_bytes) {}
  Status OpenCsv();  // appends; writes the header to a new or empty file
  Status RotateCsv();

  struct Current {
    proto::ResourceRow row;
    uint64_t last_seen = 0;  // rows_ when it last reported
  };

  std::string csv_path_;
  size_t max_history_;
  uint64_t max_csv_bytes_;
  std::ofstream csv_;
  uint64_t csv_bytes_ = 0;
  std::map<std::tuple<std::string, uint32_t, uint32_t>, Current> current_;
  std::deque<proto::ResourceRow> history_;
  uint64_t rows_ = 0;
};

}  // namespace xgdrl::explainer

#endif  // XGDRL_EXPLAINER_RESOURCE_LEDGER_H_
