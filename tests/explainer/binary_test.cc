// The real xgdrl-explainer process: its own row in resources.csv (its pid,
// plausible figures), the client's answers and exit codes, and a clear
// non-zero exit when the service is down.
#include <gtest/gtest.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "common/check.h"

extern char** environ;

namespace {

// Runs argv, returns (exit code, stdout + stderr).
std::pair<int, std::string> RunCommand(std::vector<std::string> args) {
  std::string command;
  for (const std::string& a : args) command += "'" + a + "' ";
  command += "2>&1";
  FILE* pipe = popen(command.c_str(), "r");
  XG_CHECK(pipe != nullptr);
  std::string out;
  char buffer[4096];
  while (size_t n = fread(buffer, 1, sizeof(buffer), pipe))
    out.append(buffer, n);
  const int status = pclose(pipe);
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, out};
}

class ExplainerProcess {
 public:
  explicit ExplainerProcess(const std::string& run_dir) {
    std::vector<std::string> args = {XGDRL_EXPLAINER_BIN,
                                     "--config",
                                     "orchestration/configs/smoke.textproto",
                                     "--endpoint",
                                     "tcp://127.0.0.1:*",
                                     "--weights",
                                     "none",
                                     "--run-dir",
                                     run_dir,
                                     "--report-period",
                                     "0.1"};
    int fds[2];
    XG_CHECK(pipe(fds) == 0);
    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    posix_spawn_file_actions_adddup2(&actions, fds[1], STDOUT_FILENO);
    posix_spawn_file_actions_addclose(&actions, fds[0]);
    std::vector<char*> argv;
    for (std::string& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    XG_CHECK(posix_spawn(&pid_, argv[0], &actions, nullptr, argv.data(),
                         environ) == 0);
    posix_spawn_file_actions_destroy(&actions);
    close(fds[1]);
    out_ = fdopen(fds[0], "r");
    char line[1024];
    const std::string marker = "listening on ";
    while (fgets(line, sizeof(line), out_) != nullptr) {
      std::string s(line);
      const size_t at = s.find(marker);
      if (at != std::string::npos) {
        endpoint_ = s.substr(at + marker.size());
        while (!endpoint_.empty() && isspace(endpoint_.back())) {
          endpoint_.pop_back();
        }
        break;
      }
    }
  }
  ~ExplainerProcess() { Stop(); }
  void Stop() {
    if (pid_ > 0) {
      kill(pid_, SIGTERM);
      waitpid(pid_, nullptr, 0);
      pid_ = 0;
    }
    if (out_ != nullptr) fclose(out_);
    out_ = nullptr;
  }
  const std::string& endpoint() const { return endpoint_; }
  pid_t pid() const { return pid_; }

 private:
  pid_t pid_ = 0;
  FILE* out_ = nullptr;
  std::string endpoint_;
};

TEST(ExplainerBinaryTest, LedgerClientAndServiceDown) {
  const std::string dir = (std::filesystem::temp_directory_path() /
                           ("xgdrl_explainer_bin_" + std::to_string(getpid())))
                              .string();
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  ExplainerProcess explainer(dir);
  ASSERT_FALSE(explainer.endpoint().empty());
  const std::string pid = std::to_string(explainer.pid());

  // Poll the ledger through the client until the explainer's own reports
  // are in (every 0.1 s).
  std::string out;
  for (int i = 0; i < 100; ++i) {
    auto [code, text] = RunCommand({XGDRL_EXPLAIN_BIN, "resources", "--endpoint",
                             explainer.endpoint(), "--json", "--history"});
    ASSERT_EQ(code, 0) << text;
    out = text;
    if (text.find("\"pid\":" + pid) != std::string::npos) break;
  }
  EXPECT_NE(out.find("\"role\":\"explainer\""), std::string::npos) << out;
  EXPECT_NE(out.find("\"pid\":" + pid), std::string::npos) << out;

  auto [why_code, why] = RunCommand({XGDRL_EXPLAIN_BIN, "why", "--actor", "1",
                              "--endpoint", explainer.endpoint()});
  EXPECT_EQ(why_code, 1) << why;
  EXPECT_NE(why.find("unknown actor 1"), std::string::npos) << why;

  explainer.Stop();
  std::ifstream csv(dir + "/resources.csv");
  std::string line;
  std::getline(csv, line);
  int rows = 0;
  while (std::getline(csv, line)) {
    std::vector<std::string> cells;
    std::stringstream in(line);
    for (std::string cell; std::getline(in, cell, ',');) cells.push_back(cell);
    ASSERT_EQ(cells.size(), 9u) << line;
    EXPECT_EQ(cells[1], "explainer");
    EXPECT_EQ(cells[3], pid);
    const double rss = std::stod(cells[5]), vms = std::stod(cells[7]);
    EXPECT_GT(rss, 1 << 20);
    EXPECT_GE(vms, rss);
    EXPECT_GE(std::stod(cells[8]), 2);  // threads
    EXPECT_GE(std::stod(cells[4]), 0);  // cpu %
    ++rows;
  }
  EXPECT_GE(rows, 1);

  // The service is down now: exit code 2 and a message saying so.
  auto [down_code, down] =
      RunCommand({XGDRL_EXPLAIN_BIN, "why", "--actor", "1", "--endpoint",
           explainer.endpoint(), "--timeout", "300"});
  EXPECT_EQ(down_code, 2) << down;
  EXPECT_NE(down.find("is xgdrl-explainer running"), std::string::npos) << down;
  std::filesystem::remove_all(dir);
}

}  // namespace
