// run_local_cluster.sh with the explainer: every process (replay, learner,
// actors) reports to the explainer the script started, so a live actor can
// be explained and the resource ledger has a row for each of them.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <regex>
#include <string>
#include <vector>

#include "tests/integration/frame_mutator.h"
#include "tests/integration/process.h"
#include "transport/socket.h"

namespace xgdrl {
namespace {

using Process = testing::ChildProcess;
using testing::ReadFile;

std::string TempDir(const std::string& name) {
  const std::string dir = ::testing::TempDir() + "/xgdrl_explainer_cluster_" +
                          name + "_" + std::to_string(getpid());
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

int CountMatches(const std::string& text, const std::string& pattern) {
  const std::regex re(pattern);
  return static_cast<int>(
      std::distance(std::sregex_iterator(text.begin(), text.end(), re),
                    std::sregex_iterator()));
}

TEST(ExplainerClusterTest, ActorsAndServersReportToTheScriptsExplainer) {
  const std::string dir = TempDir("script");
  const std::string run_dir = dir + "/run";
  const std::string build_dir =
      std::filesystem::path(XGDRL_EXPLAIN_BIN).parent_path().parent_path();
  setenv("XGDRL_BUILD_DIR", build_dir.c_str(), 1);
  // Short episodes, no learner update limit (the smoke preset stops at 200).
  Process script(testing::ClusterScriptArgs(
                     run_dir, 240,
                     {"--progress-period", "2", "--set", "env.max_frames=60",
                      "learner.max_updates=0"}),
                 dir + "/script.log");
  std::string text;
  auto banner =
      script.WaitFor("explainer +(tcp://127\\.0\\.0\\.1:[0-9]+)", 120, &text);
  ASSERT_TRUE(banner) << text;
  const std::string endpoint = (*banner)[1];
  ASSERT_TRUE(testing::WaitForMatch(run_dir + "/logs/actor-0.log",
                                    "\\]: episode 0 ", 120, &text))
      << script.Log();

  // Actor 0 publishes its state periodically and the learner broadcasts
  // weights every few updates: ask until both have reached the explainer.
  std::string answer;
  int rc = -1;
  for (int attempt = 0; attempt < 60 && rc != 0; ++attempt) {
    const std::string log = dir + "/why-" + std::to_string(attempt) + ".json";
    Process why({XGDRL_EXPLAIN_BIN, "why", "--actor", "0", "--json",
                 "--endpoint", endpoint, "--timeout", "2000"},
                log);
    rc = why.Wait(30);
    answer = ReadFile(log);
  }
  ASSERT_EQ(rc, 0) << answer;
  EXPECT_EQ(CountMatches(answer, "\\{\"action\":[0-9]+,"), 12) << answer;
  // The actor's state carries the lap left, which the frames do not show.
  EXPECT_EQ(CountMatches(answer, "\"lap_left\":0\\.9[0-9]*"), 1) << answer;

  // Live-socket fuzzing: 1,500 random and mutated explainer frames (fixed
  // seed); the explainer still answers the same question afterwards.
  {
    testing::FrameMutator mutator("fuzz/corpus/explain_envelope", 16);
    ASSERT_FALSE(mutator.empty());
    transport::Context context;
    auto socket =
        transport::Socket::Create(&context, transport::SocketKind::kDealer);
    ASSERT_TRUE(socket.ok() && socket->Connect(endpoint).ok());
    for (int i = 0; i < 1500; ++i) {
      ASSERT_TRUE(socket->Send(mutator.Next()).ok());
    }
    const std::string log = dir + "/why-after-fuzz.json";
    Process why({XGDRL_EXPLAIN_BIN, "why", "--actor", "0", "--json",
                 "--endpoint", endpoint, "--timeout", "20000"},
                log);
    EXPECT_EQ(why.Wait(60), 0) << ReadFile(log);
    EXPECT_EQ(CountMatches(ReadFile(log), "\\{\"action\":[0-9]+,"), 12);
  }

  // resources.csv: rows for the replay, the learner, both actors and the
  // explainer itself (role,role_index after the time column).
  const std::string csv = run_dir + "/explainer/resources.csv";
  for (const std::string role :
       {"replay,0", "learner,0", "actor,0", "actor,1", "explainer,0"}) {
    EXPECT_TRUE(
        testing::WaitForMatch(csv, "\n[0-9.]+," + role + ",", 60, &text))
        << role << " missing from " << csv << ":\n"
        << text;
  }
  // SIGTERM, as supervisors stop it; Ctrl-C is covered by ClusterScriptTest.
  EXPECT_EQ(script.Stop(SIGTERM, 120), 0) << script.Log();
}

}  // namespace
}  // namespace xgdrl
