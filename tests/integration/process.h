// Test helpers for cluster tests: child processes whose stdout and stderr go
// to a log file, and bounded waits for log lines.
#ifndef XGDRL_TESTS_INTEGRATION_PROCESS_H_
#define XGDRL_TESTS_INTEGRATION_PROCESS_H_

#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <fstream>
#include <optional>
#include <regex>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "common/check.h"

extern char** environ;

namespace xgdrl::testing {

inline std::string ReadFile(const std::string& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// Waits until `path` contains a match of `pattern`; returns the first match
// (with its groups), or nullopt after timeout_s.
inline std::optional<std::smatch> WaitForMatch(const std::string& path,
                                               const std::string& pattern,
                                               double timeout_s,
                                               std::string* text) {
  const std::regex re(pattern);
  const auto end = std::chrono::steady_clock::now() +
                   std::chrono::milliseconds(int64_t(timeout_s * 1000));
  while (true) {
    *text = ReadFile(path);
    std::smatch m;
    if (std::regex_search(*text, m, re)) return m;
    if (std::chrono::steady_clock::now() > end) return std::nullopt;
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
}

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

// A child process in a process group of its own. On destruction (a test
// that failed before stopping it), if still running, it gets SIGTERM and
// 60 s to exit, as a cluster script needs to stop the roles it started in
// their own sessions; then its whole group is SIGKILLed and it is reaped.
// So a failed test leaves no process behind.
class Process {
 public:
  Process(std::vector<std::string> args, const std::string& log_path)
      : log_(log_path) {
    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    posix_spawn_file_actions_addopen(&actions, STDOUT_FILENO, log_path.c_str(),
                                     O_WRONLY | O_CREAT | O_APPEND, 0644);
    posix_spawn_file_actions_adddup2(&actions, STDOUT_FILENO, STDERR_FILENO);
    posix_spawnattr_t attr;
    posix_spawnattr_init(&attr);
    posix_spawnattr_setflags(&attr, POSIX_SPAWN_SETPGROUP);
    posix_spawnattr_setpgroup(&attr, 0);  // its own group, id = its pid
    std::vector<char*> argv;
    for (std::string& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    XG_CHECK(posix_spawn(&pid_, argv[0], &actions, &attr, argv.data(),
                         environ) == 0)
        << "cannot start " << args[0];
    posix_spawnattr_destroy(&attr);
    posix_spawn_file_actions_destroy(&actions);
  }
  Process(const Process&) = delete;
  Process& operator=(const Process&) = delete;
  ~Process() {
    if (pid_ <= 0) return;
    const pid_t group = pid_;  // Stop resets pid_
    if (Stop(SIGTERM, 60) == -1) kill(-group, SIGKILL);
  }

  pid_t pid() const { return pid_; }
  const std::string& log_path() const { return log_; }
  std::string Log() const { return ReadFile(log_); }
  std::optional<std::smatch> WaitFor(const std::string& pattern,
                                     double timeout_s, std::string* text) {
    return WaitForMatch(log_, pattern, timeout_s, text);
  }

  // Sends `signal` and waits up to timeout_s for the exit; returns the exit
  // status, 128 + signal if killed by one, or -1 if it is still running
  // (then it is SIGKILLed).
  int Stop(int signal, double timeout_s) {
    if (pid_ <= 0) return -1;
    kill(pid_, signal);
    return Wait(timeout_s);
  }
  int Wait(double timeout_s) {
    const auto end = std::chrono::steady_clock::now() +
                     std::chrono::milliseconds(int64_t(timeout_s * 1000));
    int status = 0;
    while (waitpid(pid_, &status, WNOHANG) == 0) {
      if (std::chrono::steady_clock::now() > end) {
        kill(pid_, SIGKILL);
        waitpid(pid_, nullptr, 0);
        pid_ = -1;
        return -1;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    pid_ = -1;
    return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  }

 private:
  pid_t pid_ = -1;
  std::string log_;
};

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
