#include "learner/metrics.h"

#include <algorithm>
#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

namespace xgdrl::learner {
namespace {

std::string Errno(const std::string& what, const std::string& path) {
  return what + " " + path + ": " + std::strerror(errno);
}

// Shortest round-trip text of a double (max_digits10), as CSV cells.
std::string Num(double v) {
  std::ostringstream os;
  os.precision(9);
  os << v;
  return os.str();
}

}  // namespace

CsvFile::~CsvFile() {
  if (file_ != nullptr) std::fclose(file_);
}

Status CsvFile::Open(const std::string& path, const std::string& header,
                     bool append) {
  path_ = path;
  columns_ = 0;
  if (append) {
    // A file begun by an older build may have fewer (leading) columns: its
    // rows keep that many cells, so the file stays well-formed.
    std::FILE* in = std::fopen(path.c_str(), "r");
    if (in != nullptr) {
      char line[4096];
      if (std::fgets(line, sizeof(line), in) != nullptr) {
        std::string existing(line);
        while (!existing.empty() &&
               (existing.back() == '\n' || existing.back() == '\r')) {
          existing.pop_back();
        }
        if (existing != header && header.rfind(existing + ",", 0) == 0) {
          columns_ = 1 + std::count(existing.begin(), existing.end(), ',');
        }
      }
      std::fclose(in);
    }
  }
  file_ = std::fopen(path.c_str(), append ? "a" : "w");
  if (file_ == nullptr) return UnavailableError(Errno("cannot open", path));
  if (std::ftell(file_) == 0) {
    columns_ = 0;
    return WriteRow(header);
  }
  return Status::Ok();
}

Status CsvFile::WriteRow(const std::string& full_row) {
  std::string row = full_row;
  if (columns_ > 0) {
    size_t cut = 0;
    for (size_t c = 0; c < columns_ && cut != std::string::npos; ++c) {
      cut = row.find(',', c == 0 ? 0 : cut + 1);
    }
    if (cut != std::string::npos) row.resize(cut);
  }
  if (std::fputs(row.c_str(), file_) < 0 || std::fputc('\n', file_) < 0) {
    return UnavailableError(Errno("cannot write", path_));
  }
  return Status::Ok();
}

Status CsvFile::Flush() {
  if (file_ != nullptr && std::fflush(file_) != 0) {
    return UnavailableError(Errno("cannot flush", path_));
  }
  return Status::Ok();
}

StatusOr<EpisodesAfter> EpisodesAfterCheckpoint(const std::string& csv_path,
                                                uint64_t counted) {
  EpisodesAfter after{counted, 0};
  std::ifstream in(csv_path);
  if (!in) return after;
  std::string line;
  if (!std::getline(in, line)) return after;
  // The frames column (absent in files of older builds).
  int frames_column = -1;
  {
    std::stringstream header(line);
    std::string cell;
    for (int i = 0; std::getline(header, cell, ','); ++i) {
      if (cell == "frames") frames_column = i;
    }
  }
  for (uint64_t row = 2; std::getline(in, line); ++row) {
    if (line.empty()) continue;
    std::stringstream cells(line);
    std::string cell;
    uint64_t episode = 0, frames = 0;
    for (int i = 0; std::getline(cells, cell, ','); ++i) {
      char* end = nullptr;
      if (i == 0 || i == frames_column) {
        const unsigned long long v = std::strtoull(cell.c_str(), &end, 10);
        if (cell.empty() || *end != '\0') {
          return DataLossError(csv_path + " row " + std::to_string(row) +
                               ": not a count: \"" + cell + "\"");
        }
        (i == 0 ? episode : frames) = v;
      }
    }
    if (episode > counted) {
      after.last_episode = std::max(after.last_episode, episode);
      after.frames += frames;
    }
  }
  return after;
}

Status MetricsWriter::Open(const std::string& dir, bool append) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) {
    return UnavailableError("cannot create " + dir + ": " + ec.message());
  }
  XG_RETURN_IF_ERROR(episodes_.Open(
      dir + "/episodes.csv",
      "episode,actor,actor_episode,return,length,lap_finished,epsilon,mean_q,"
      "mean_p_learning,mean_p_introspection,tiles_visited,tiles_total,"
      "weights_version,learner_step,wall_time_s,frames",
      append));
  XG_RETURN_IF_ERROR(losses_.Open(
      dir + "/losses.csv",
      "step,q_loss,p_loss,mean_abs_td,replay_size,wall_time_s,s_loss", append));
  return resources_.Open(dir + "/resources.csv",
                         "unix_time_s,role,role_index,pid,cpu_percent,"
                         "rss_bytes,peak_rss_bytes,vms_bytes,threads",
                         append);
}

Status MetricsWriter::WriteEpisode(uint64_t episode,
                                   const proto::EpisodeStats& s,
                                   uint64_t learner_step, double wall_time_s) {
  std::ostringstream row;
  row << episode << ',' << s.actor_id() << ',' << s.episode() << ','
      << Num(s.episode_return()) << ',' << s.length() << ','
      << (s.lap_finished() ? 1 : 0) << ',' << Num(s.epsilon()) << ','
      << (s.has_mean_q() ? Num(s.mean_q()) : "") << ','
      << (s.has_mean_p_learning() ? Num(s.mean_p_learning()) : "") << ','
      << (s.has_mean_p_introspection() ? Num(s.mean_p_introspection()) : "")
      << ',' << s.tiles_visited() << ',' << s.tiles_total() << ','
      << s.weights_version() << ',' << learner_step << ',' << Num(wall_time_s)
      << ',' << s.frames();
  return episodes_.WriteRow(row.str());
}

Status MetricsWriter::WriteLosses(uint64_t step, float q_loss,
                                  std::optional<float> p_loss,
                                  std::optional<float> s_loss,
                                  float mean_abs_td, uint64_t replay_size,
                                  double wall_time_s) {
  std::ostringstream row;
  row << step << ',' << Num(q_loss) << ',' << (p_loss ? Num(*p_loss) : "")
      << ',' << Num(mean_abs_td) << ',' << replay_size << ','
      << Num(wall_time_s) << ',' << (s_loss ? Num(*s_loss) : "");
  return losses_.WriteRow(row.str());
}

Status MetricsWriter::WriteResources(const proto::ResourceReport& r,
                                     double unix_time_s) {
  std::ostringstream row;
  std::string role = r.role();  // peer text: keep the CSV well-formed
  for (char& c : role) {
    if (c == ',' || c == '\n' || c == '\r' || c == '"') c = '_';
  }
  row << Num(unix_time_s) << ',' << role << ',' << r.role_index() << ','
      << r.pid() << ',' << Num(r.cpu_percent()) << ',' << r.rss_bytes() << ','
      << r.peak_rss_bytes() << ',' << r.vms_bytes() << ',' << r.threads();
  return resources_.WriteRow(row.str());
}

Status MetricsWriter::Flush() {
  XG_RETURN_IF_ERROR(episodes_.Flush());
  XG_RETURN_IF_ERROR(losses_.Flush());
  return resources_.Flush();
}

}  // namespace xgdrl::learner
