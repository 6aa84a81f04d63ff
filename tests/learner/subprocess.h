// Test helper: runs a binary as a child process with its stdout on a pipe
// (stderr inherited, so its log lands in the test output), reads lines with
// a deadline, sends signals and waits with a deadline.
#ifndef XGDRL_TESTS_LEARNER_SUBPROCESS_H_
#define XGDRL_TESTS_LEARNER_SUBPROCESS_H_

#include <poll.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "common/check.h"

namespace xgdrl::learner::testing {

class Subprocess {
 public:
  explicit Subprocess(const std::vector<std::string>& argv) {
    int fds[2];
    XG_CHECK(pipe(fds) == 0);
    pid_ = fork();
    XG_CHECK(pid_ >= 0);
    if (pid_ == 0) {
      dup2(fds[1], STDOUT_FILENO);
      close(fds[0]);
      close(fds[1]);
      std::vector<char*> args;
      for (const std::string& a : argv)
        args.push_back(const_cast<char*>(a.c_str()));
      args.push_back(nullptr);
      execv(args[0], args.data());
      _exit(127);
    }
    close(fds[1]);
    out_ = fds[0];
  }
  ~Subprocess() {
    if (pid_ > 0 && !exited_) {
      kill(pid_, SIGKILL);
      waitpid(pid_, nullptr, 0);
    }
    close(out_);
  }

  // The next stdout line containing `needle`, or nullopt at the deadline/EOF.
  std::optional<std::string> ReadLineWith(const std::string& needle,
                                          std::chrono::milliseconds timeout) {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    while (true) {
      size_t nl;
      while ((nl = buffer_.find('\n')) != std::string::npos) {
        std::string line = buffer_.substr(0, nl);
        buffer_.erase(0, nl + 1);
        if (line.find(needle) != std::string::npos) return line;
      }
      const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(
          deadline - std::chrono::steady_clock::now());
      if (left.count() <= 0) return std::nullopt;
      pollfd p{out_, POLLIN, 0};
      if (poll(&p, 1, static_cast<int>(left.count())) <= 0) continue;
      char chunk[4096];
      const ssize_t n = read(out_, chunk, sizeof(chunk));
      if (n <= 0) return std::nullopt;
      buffer_.append(chunk, n);
    }
  }

  void Signal(int sig) { kill(pid_, sig); }

  // Exit code, or nullopt if still running at the deadline (-signal if
  // killed by one).
  std::optional<int> Wait(std::chrono::milliseconds timeout) {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    while (true) {
      int status = 0;
      const pid_t r = waitpid(pid_, &status, WNOHANG);
      if (r == pid_) {
        exited_ = true;
        return WIFEXITED(status) ? WEXITSTATUS(status) : -WTERMSIG(status);
      }
      if (std::chrono::steady_clock::now() >= deadline) return std::nullopt;
      // Polling a child's exit: there is no fd to wait on without SIGCHLD
      // plumbing; 5 ms granularity keeps the test fast.
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
  }

 private:
  pid_t pid_ = -1;
  int out_ = -1;
  bool exited_ = false;
  std::string buffer_;
};

// "... listening on tcp://127.0.0.1:40123" -> the token after `key`.
inline std::string TokenAfter(const std::string& line, const std::string& key) {
  const size_t at = line.find(key);
  XG_CHECK(at != std::string::npos) << key << " not in " << line;
  const size_t begin = at + key.size();
  size_t end = line.find_first_of(", \n", begin);
  return line.substr(
      begin, end == std::string::npos ? std::string::npos : end - begin);
}

}  // namespace xgdrl::learner::testing

#endif  // XGDRL_TESTS_LEARNER_SUBPROCESS_H_
