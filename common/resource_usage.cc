#include "common/resource_usage.h"

#include <unistd.h>

#include <chrono>
#include <fstream>
#include <sstream>

namespace xgdrl {
namespace {

std::string ProcPath(int64_t pid, const char* leaf) {
  return "/proc/" + (pid == 0 ? std::string("self") : std::to_string(pid)) +
         "/" + leaf;
}

double WallSeconds() {
  return std::chrono::duration<double>(
             std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

// "VmRSS:     1234 kB" -> bytes.
int64_t KbField(const std::string& line) {
  std::istringstream in(line.substr(line.find(':') + 1));
  int64_t kb = 0;
  in >> kb;
  return kb * 1024;
}

}  // namespace

StatusOr<ResourceUsage> ReadResourceUsage(int64_t pid) {
  ResourceUsage u;
  u.pid = pid == 0 ? static_cast<int64_t>(getpid()) : pid;

  std::ifstream stat(ProcPath(pid, "stat"));
  std::string text((std::istreambuf_iterator<char>(stat)),
                   std::istreambuf_iterator<char>());
  // The command name (field 2) may hold spaces and parentheses: parse after
  // the last ')'.
  size_t close = text.rfind(')');
  if (!stat || close == std::string::npos) {
    return NotFoundError("cannot read " + ProcPath(pid, "stat"));
  }
  std::istringstream fields(text.substr(close + 2));
  // Fields from 3 (state) on; utime and stime are fields 14 and 15.
  std::string field;
  double utime = 0, stime = 0;
  for (int index = 3; index <= 15 && fields >> field; ++index) {
    if (index == 14) utime = std::stod(field);
    if (index == 15) stime = std::stod(field);
  }
  u.cpu_seconds_total =
      (utime + stime) / static_cast<double>(sysconf(_SC_CLK_TCK));

  std::ifstream status(ProcPath(pid, "status"));
  if (!status) return NotFoundError("cannot read " + ProcPath(pid, "status"));
  for (std::string line; std::getline(status, line);) {
    if (line.rfind("VmRSS:", 0) == 0)
      u.rss_bytes = KbField(line);
    else if (line.rfind("VmHWM:", 0) == 0)
      u.peak_rss_bytes = KbField(line);
    else if (line.rfind("VmSize:", 0) == 0)
      u.vms_bytes = KbField(line);
    else if (line.rfind("Threads:", 0) == 0) {
      u.threads = std::stoll(line.substr(line.find(':') + 1));
    }
  }
  return u;
}

ResourceSampler::ResourceSampler(int64_t pid) : pid_(pid) {
  StatusOr<ResourceUsage> first = ReadResourceUsage(pid_);
  if (first.ok()) {
    last_cpu_seconds_ = first->cpu_seconds_total;
    last_wall_seconds_ = WallSeconds();
  }
}

StatusOr<ResourceUsage> ResourceSampler::Sample() {
  XG_ASSIGN_OR_RETURN(ResourceUsage u, ReadResourceUsage(pid_));
  double now = WallSeconds();
  if (last_cpu_seconds_ >= 0 && now > last_wall_seconds_) {
    u.cpu_percent = 100.0 * (u.cpu_seconds_total - last_cpu_seconds_) /
                    (now - last_wall_seconds_);
  }
  last_cpu_seconds_ = u.cpu_seconds_total;
  last_wall_seconds_ = now;
  return u;
}

}  // namespace xgdrl
