// The one way tests run a binary: a child process in a process group of its
// own, with its stdout either on a pipe (ReadLineWith: servers that print
// their bound port; stderr inherited, so their log lands in the test output)
// or, with stderr, appended to a log file (Log, WaitFor: the cluster script
// and what it starts). Waits are bounded. On destruction, if still running
// (a test that failed before stopping it), it gets SIGTERM and 60 s to exit,
// as a cluster script needs to stop the roles it started in their own
// sessions; then its whole group is SIGKILLed and it is reaped. So a failed
// test leaves no process behind.
#ifndef XGDRL_TESTS_UTIL_CHILD_PROCESS_H_
#define XGDRL_TESTS_UTIL_CHILD_PROCESS_H_

#include <fcntl.h>
#include <poll.h>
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

// "... listening on tcp://127.0.0.1:40123" -> the token after `key`.
inline std::string TokenAfter(const std::string& line, const std::string& key) {
  const size_t at = line.find(key);
  XG_CHECK(at != std::string::npos) << key << " not in " << line;
  const size_t begin = at + key.size();
  size_t end = line.find_first_of(", \n", begin);
  return line.substr(
      begin, end == std::string::npos ? std::string::npos : end - begin);
}

class ChildProcess {
 public:
  // stdout on a pipe, stderr inherited.
  explicit ChildProcess(std::vector<std::string> args) {
    int fds[2];
    XG_CHECK(pipe(fds) == 0);
    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    posix_spawn_file_actions_adddup2(&actions, fds[1], STDOUT_FILENO);
    posix_spawn_file_actions_addclose(&actions, fds[0]);
    posix_spawn_file_actions_addclose(&actions, fds[1]);
    Spawn(args, &actions);
    posix_spawn_file_actions_destroy(&actions);
    close(fds[1]);
    out_ = fds[0];
  }
  // stdout and stderr appended to log_path.
  ChildProcess(std::vector<std::string> args, const std::string& log_path)
      : log_(log_path) {
    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    posix_spawn_file_actions_addopen(&actions, STDOUT_FILENO, log_path.c_str(),
                                     O_WRONLY | O_CREAT | O_APPEND, 0644);
    posix_spawn_file_actions_adddup2(&actions, STDOUT_FILENO, STDERR_FILENO);
    Spawn(args, &actions);
    posix_spawn_file_actions_destroy(&actions);
  }
  ChildProcess(const ChildProcess&) = delete;
  ChildProcess& operator=(const ChildProcess&) = delete;
  ~ChildProcess() {
    if (pid_ > 0) {
      const pid_t group = pid_;  // Stop resets pid_
      if (Stop(SIGTERM, 60) == -1) kill(-group, SIGKILL);
    }
    if (out_ >= 0) close(out_);
  }

  pid_t pid() const { return pid_; }

  // Pipe mode: the next stdout line containing `needle`, or nullopt at the
  // deadline or at the end of its output.
  std::optional<std::string> ReadLineWith(const std::string& needle,
                                          std::chrono::milliseconds timeout) {
    XG_CHECK(out_ >= 0) << "ReadLineWith needs the pipe mode";
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    while (true) {
      size_t nl;
      while ((nl = buffer_.find('\n')) != std::string::npos) {
        std::string line = buffer_.substr(0, nl);
        buffer_.erase(0, nl + 1);
        if (line.find(needle) != std::string::npos) return line;
      }
      if (ReadMore(deadline) != Read::kMore) return std::nullopt;
    }
  }

  // Pipe mode: everything it writes until it closes its stdout, or nullopt
  // at the deadline.
  std::optional<std::string> ReadToEnd(std::chrono::milliseconds timeout) {
    XG_CHECK(out_ >= 0) << "ReadToEnd needs the pipe mode";
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    Read r;
    while ((r = ReadMore(deadline)) == Read::kMore) {
    }
    if (r == Read::kDeadline) return std::nullopt;
    std::string all;
    all.swap(buffer_);
    return all;
  }

  // Log mode: the log so far, and a bounded wait for a regex in it.
  const std::string& log_path() const { return log_; }
  std::string Log() const { return ReadFile(log_); }
  std::optional<std::smatch> WaitFor(const std::string& pattern,
                                     double timeout_s, std::string* text) {
    return WaitForMatch(log_, pattern, timeout_s, text);
  }

  void Signal(int signal) {
    if (pid_ > 0) kill(pid_, signal);
  }
  // Sends `signal` and waits up to timeout_s for the exit; returns as Wait.
  int Stop(int signal, double timeout_s) {
    if (pid_ <= 0) return -1;
    kill(pid_, signal);
    return Wait(timeout_s);
  }
  // Waits up to timeout_s for the exit; returns the exit status, 128 +
  // signal if killed by one, or -1 if it was still running (then it is
  // SIGKILLed and reaped).
  int Wait(double timeout_s) {
    if (pid_ <= 0) return -1;
    const auto end = std::chrono::steady_clock::now() +
                     std::chrono::milliseconds(int64_t(timeout_s * 1000));
    int status = 0;
    // Polling a child's exit: there is no fd to wait on without SIGCHLD
    // plumbing; 5 ms granularity keeps the tests fast.
    while (waitpid(pid_, &status, WNOHANG) == 0) {
      if (std::chrono::steady_clock::now() > end) {
        kill(pid_, SIGKILL);
        waitpid(pid_, nullptr, 0);
        pid_ = -1;
        return -1;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    pid_ = -1;
    return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  }

 private:
  enum class Read { kMore, kEnd, kDeadline };
  // Appends what the pipe has (waiting until `deadline`) to buffer_.
  Read ReadMore(std::chrono::steady_clock::time_point deadline) {
    while (true) {
      const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(
          deadline - std::chrono::steady_clock::now());
      if (left.count() <= 0) return Read::kDeadline;
      pollfd p{out_, POLLIN, 0};
      if (poll(&p, 1, static_cast<int>(left.count())) <= 0) continue;
      char chunk[4096];
      const ssize_t n = read(out_, chunk, sizeof(chunk));
      if (n <= 0) return Read::kEnd;
      buffer_.append(chunk, n);
      return Read::kMore;
    }
  }

  void Spawn(std::vector<std::string>& args,
             const posix_spawn_file_actions_t* actions) {
    posix_spawnattr_t attr;
    posix_spawnattr_init(&attr);
    posix_spawnattr_setflags(&attr, POSIX_SPAWN_SETPGROUP);
    posix_spawnattr_setpgroup(&attr, 0);  // its own group, id = its pid
    std::vector<char*> argv;
    for (std::string& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    XG_CHECK(
        posix_spawn(&pid_, argv[0], actions, &attr, argv.data(), environ) == 0)
        << "cannot start " << args[0];
    posix_spawnattr_destroy(&attr);
  }

  pid_t pid_ = -1;
  int out_ = -1;        // pipe mode: the read end of stdout
  std::string log_;     // log mode: the file
  std::string buffer_;  // pipe mode: read but not yet returned
};

}  // namespace xgdrl::testing

#endif  // XGDRL_TESTS_UTIL_CHILD_PROCESS_H_
