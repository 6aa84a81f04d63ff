// Test helpers for cluster tests: bounded waits for log lines and files, and
// the cluster script's arguments (child processes: tests/util/child_process.h).
#ifndef XGDRL_TESTS_INTEGRATION_PROCESS_H_
#define XGDRL_TESTS_INTEGRATION_PROCESS_H_

#include <chrono>
#include <fstream>
#include <optional>
#include <regex>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "common/check.h"
#include "tests/util/child_process.h"

namespace xgdrl::testing {

// Occurrences of `needle` in `text`.
inline int CountOf(const std::string& text, const std::string& needle) {
  int n = 0;
  for (size_t at = text.find(needle); at != std::string::npos;
       at = text.find(needle, at + needle.size())) {
    ++n;
  }
  return n;
}

// Waits until `path` contains `needle` at least `count` times (a literal:
// no regex over long logs); false after timeout_s.
inline bool WaitForCount(const std::string& path, const std::string& needle,
                         int count, double timeout_s) {
  const auto end = std::chrono::steady_clock::now() +
                   std::chrono::milliseconds(int64_t(timeout_s * 1000));
  while (CountOf(ReadFile(path), needle) < count) {
    if (std::chrono::steady_clock::now() > end) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  return true;
}

// Waits until `path` exists; false after timeout_s.
inline bool WaitForFile(const std::string& path, double timeout_s) {
  const auto end = std::chrono::steady_clock::now() +
                   std::chrono::milliseconds(int64_t(timeout_s * 1000));
  while (!std::ifstream(path).good()) {
    if (std::chrono::steady_clock::now() > end) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  return true;
}

// argv of orchestration/run_local_cluster.sh (run from the source tree, as
// ctest does): 2 actors, the smoke preset, run_dir, --duration seconds, then
// `extra` (flags; a --set list goes last).
inline std::vector<std::string> ClusterScriptArgs(
    const std::string& run_dir, int seconds,
    const std::vector<std::string>& extra) {
  std::vector<std::string> args = {"/bin/bash",
                                   "orchestration/run_local_cluster.sh",
                                   "--no-build",
                                   "--actors",
                                   "2",
                                   "--config",
                                   "orchestration/configs/smoke.textproto",
                                   "--run-dir",
                                   run_dir,
                                   "--duration",
                                   std::to_string(seconds)};
  args.insert(args.end(), extra.begin(), extra.end());
  return args;
}

}  // namespace xgdrl::testing

#endif  // XGDRL_TESTS_INTEGRATION_PROCESS_H_
