// ResourceSampler: a process's own CPU, memory and thread figures from /proc.
//
// Every xgdrl process samples itself and reports over the network, so the
// ledger works across hosts. Linux only.
//
//   ResourceSampler sampler;             // remembers the first reading
//   StatusOr<ResourceUsage> u = sampler.Sample();
//
// cpu_percent is the share of one core used since the previous Sample() (or
// since construction): 100 means one core fully busy, 200 two cores.
// Not thread-safe; one sampler per reporting loop.
#ifndef XGDRL_COMMON_RESOURCE_USAGE_H_
#define XGDRL_COMMON_RESOURCE_USAGE_H_

#include <cstdint>
#include <string>

#include "common/status.h"

namespace xgdrl {

struct ResourceUsage {
  int64_t pid = 0;
  double cpu_percent = 0;        // since the previous sample, of one core
  double cpu_seconds_total = 0;  // user + system since the process began
  int64_t rss_bytes = 0;         // resident set size
  int64_t peak_rss_bytes = 0;    // VmHWM: the high-water mark of rss
  int64_t vms_bytes = 0;         // virtual size (the paper's "memory")
  int64_t threads = 0;
};

class ResourceSampler {
 public:
  // pid 0 means this process.
  explicit ResourceSampler(int64_t pid = 0);

  StatusOr<ResourceUsage> Sample();

 private:
  int64_t pid_;
  double last_cpu_seconds_ = -1;
  double last_wall_seconds_ = 0;
};

// Reads /proc/<pid>/stat and /proc/<pid>/status once; cpu_percent is left 0.
StatusOr<ResourceUsage> ReadResourceUsage(int64_t pid = 0);

}  // namespace xgdrl

#endif  // XGDRL_COMMON_RESOURCE_USAGE_H_
