// The learner's CSV outputs (one row per line, comma separated, header row
// first; empty cells for values an actor did not send):
//   episodes.csv  episode,actor,actor_episode,return,length,lap_finished,
//                 epsilon,mean_q,mean_p_learning,mean_p_introspection,
//                 tiles_visited,tiles_total,weights_version,learner_step,
//                 wall_time_s,frames
//     episode = 1-based count of episodes the learner received; wall_time_s
//     = training wall time (continues across --resume); frames = the
//     episode's env frames.
//   losses.csv    step,q_loss,p_loss,mean_abs_td,replay_size,wall_time_s,
//                 s_loss
//     one row per learner update (p_loss / s_loss empty when P / the
//     success network is not trained).
//   resources.csv unix_time_s,role,role_index,pid,cpu_percent,rss_bytes,
//                 peak_rss_bytes,vms_bytes,threads
//     reports sent to the learner's stats endpoint, stamped on receipt with
//     the Unix time (the explainer's ledger uses the same columns). Files
//     begun before 2026-12-14 keep their wall_time_s header on resume.
//
// On resume the files are appended to (no second header). Rows are buffered
// and written out by Flush() (the learner flushes every second and at
// checkpoints). Blocking file I/O; not thread-safe.
#ifndef XGDRL_LEARNER_METRICS_H_
#define XGDRL_LEARNER_METRICS_H_

#include <cstdint>
#include <cstdio>
#include <optional>
#include <string>

#include "common/status.h"
#include "proto/wire.pb.h"

namespace xgdrl::learner {

class CsvFile {
 public:
  CsvFile() = default;
  ~CsvFile();
  CsvFile(const CsvFile&) = delete;
  CsvFile& operator=(const CsvFile&) = delete;

  // append: keep existing rows (write the header only if the file is empty).
  // An existing header that is a leading part of `header` (a file of an
  // older build, before columns were added at the end) is kept, and rows
  // are cut to its columns.
  Status Open(const std::string& path, const std::string& header, bool append);
  bool is_open() const { return file_ != nullptr; }
  Status WriteRow(const std::string& row);  // without the newline
  Status Flush();
  const std::string& path() const { return path_; }

 private:
  std::FILE* file_ = nullptr;
  std::string path_;
  size_t columns_ = 0;  // > 0: cut rows to this many cells
};

// Episodes episodes.csv has beyond the first `counted` (those a learner
// counted after its last checkpoint, before it crashed): the last episode
// number and their env frames. A resumed learner continues from there, so
// its counter matches the file and no episode number appears twice.
// Missing file: {counted, 0}. DataLoss for a malformed row.
struct EpisodesAfter {
  uint64_t last_episode = 0;
  uint64_t frames = 0;
};
StatusOr<EpisodesAfter> EpisodesAfterCheckpoint(const std::string& csv_path,
                                                uint64_t counted);

class MetricsWriter {
 public:
  // Opens the three files in `dir` (created if missing).
  Status Open(const std::string& dir, bool append);

  Status WriteEpisode(uint64_t episode, const proto::EpisodeStats& stats,
                      uint64_t learner_step, double wall_time_s);
  Status WriteLosses(uint64_t step, float q_loss, std::optional<float> p_loss,
                     std::optional<float> s_loss, float mean_abs_td,
                     uint64_t replay_size, double wall_time_s);
  Status WriteResources(const proto::ResourceReport& report,
                        double unix_time_s);
  Status Flush();

 private:
  CsvFile episodes_;
  CsvFile losses_;
  CsvFile resources_;
};

}  // namespace xgdrl::learner

#endif  // XGDRL_LEARNER_METRICS_H_
