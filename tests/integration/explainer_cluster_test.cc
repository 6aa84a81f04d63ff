// run_local_cluster.sh with the explainer: every process (replay, learner,
// actors) reports to the explainer the script started, so a live actor can
// be explained and the resource ledger has a row for each of them.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <memory>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

#include "monitoring/explain_wire.h"
#include "tests/integration/frame_mutator.h"
#include "tests/integration/process.h"
#include "tests/util/handshake_monitor.h"
#include "transport/curve.h"
#include "transport/envelope.h"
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

// run_local_cluster.sh in a fresh TempDir(name): the smoke preset for at
// most 240 s with `flags` first, short episodes and no learner update limit
// (the smoke preset stops at 200); its output in DIR/script.log.
struct ScriptRun {
  std::string dir, run_dir;
  std::unique_ptr<Process> process;
};
ScriptRun StartScript(const std::string& name, std::vector<std::string> flags) {
  ScriptRun run;
  run.dir = TempDir(name);
  run.run_dir = run.dir + "/run";
  const std::string build_dir =
      std::filesystem::path(XGDRL_EXPLAIN_BIN).parent_path().parent_path();
  setenv("XGDRL_BUILD_DIR", build_dir.c_str(), 1);
  for (const char* a : {"--progress-period", "2", "--set", "env.max_frames=60",
                        "learner.max_updates=0"}) {
    flags.push_back(a);
  }
  run.process = std::make_unique<Process>(
      testing::ClusterScriptArgs(run.run_dir, 240, flags),
      run.dir + "/script.log");
  return run;
}

TEST(ExplainerClusterTest, ActorsAndServersReportToTheScriptsExplainer) {
  ScriptRun run = StartScript("script", {});
  const std::string &dir = run.dir, &run_dir = run.run_dir;
  Process& script = *run.process;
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
    // The explainer drains its 100-message queue at its own pace, slowly
    // under a sanitizer on a loaded machine: the test is that it survives
    // the frames, so a full queue waits rather than failing the send.
    transport::SocketOptions options;
    options.send_timeout_ms = 30000;
    auto socket = transport::Socket::Create(
        &context, transport::SocketKind::kDealer, options);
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

// The lines of RUN_DIR/keys/curve.sets ("endpoints.curve.F=path").
std::vector<std::string> CurveSets(const std::string& run_dir) {
  std::vector<std::string> sets;
  std::istringstream lines(ReadFile(run_dir + "/keys/curve.sets"));
  for (std::string line; std::getline(lines, line);) {
    if (!line.empty()) sets.push_back(line);
  }
  return sets;
}

// Connects a DEALER or SUB of `context` to `endpoint`, sends `frames` (if
// any), and returns whether no handshake succeeded within 20 s (the usual
// answer, a failed handshake, comes within milliseconds; twice in clean-clone
// runs under ctest -j2 a keyless peer saw no handshake event at all for 20
// and 60 s, which is as refused); then checks that nothing came back within
// 1 s.
bool RefusedAndSilent(transport::Context* context, transport::SocketKind kind,
                      const std::string& endpoint,
                      const std::vector<std::string>& frames,
                      const std::string& name) {
  auto socket = transport::Socket::Create(context, kind);
  EXPECT_TRUE(socket.ok());
  if (!socket.ok()) return false;
  testing::HandshakeMonitor monitor(context->zmq(), socket->raw(), name);
  EXPECT_TRUE(socket->Connect(endpoint).ok());
  for (const std::string& f : frames) EXPECT_TRUE(socket->Send(f).ok());
  const int handshake = monitor.Next(std::chrono::milliseconds(20000));
  EXPECT_NE(handshake, 1) << name << ": the handshake succeeded";
  auto got = socket->Receive(std::chrono::milliseconds(1000));
  EXPECT_EQ(got.status().code(), StatusCode::kDeadlineExceeded)
      << name << " received something";
  return handshake != 1;
}

// --secure: the cluster trains over CURVE, the user's xgdrl-explain with the
// run's keys is answered, and every server refuses a peer without a key or
// with an unlisted one: no weights, no stored transitions, no ledger rows.
TEST(ExplainerClusterTest, SecureClusterRefusesPeersWithoutTheClientKey) {
  ScriptRun run = StartScript("secure", {"--secure"});
  const std::string &dir = run.dir, &run_dir = run.run_dir;
  Process& script = *run.process;
  std::string text;
  const std::string ep = "(tcp://127\\.0\\.0\\.1:[0-9]+)";
  auto banner = script.WaitFor("replay +" + ep + "\n +weights +" + ep +
                                   "\n +stats +" + ep + "\n +explainer +" + ep,
                               120, &text);
  ASSERT_TRUE(banner) << text;
  const std::string replay = (*banner)[1], weights = (*banner)[2],
                    explainer = (*banner)[4];
  EXPECT_NE(text.find("security   CURVE"), std::string::npos) << text;
  ASSERT_TRUE(testing::WaitForMatch(run_dir + "/logs/actor-0.log",
                                    "\\]: episode 0 ", 120, &text))
      << script.Log();

  // A member's query, with the run's keys: answered.
  std::vector<std::string> why_args = {XGDRL_EXPLAIN_BIN,
                                       "why",
                                       "--actor",
                                       "0",
                                       "--json",
                                       "--endpoint",
                                       explainer,
                                       "--timeout",
                                       "2000",
                                       "--config",
                                       "orchestration/configs/smoke.textproto",
                                       "--set"};
  for (const std::string& set : CurveSets(run_dir)) why_args.push_back(set);
  int rc = -1;
  std::string answer;
  for (int attempt = 0; attempt < 60 && rc != 0; ++attempt) {
    const std::string log = dir + "/why-" + std::to_string(attempt) + ".json";
    Process why(why_args, log);
    rc = why.Wait(30);
    answer = ReadFile(log);
  }
  ASSERT_EQ(rc, 0) << answer;
  EXPECT_EQ(CountMatches(answer, "\\{\"action\":[0-9]+,"), 12) << answer;

  // Keyless peers: the same query times out; no weights; the replay and the
  // explainer never see the forged chunk and resource report.
  {
    const std::string log = dir + "/why-keyless.json";
    Process why({XGDRL_EXPLAIN_BIN, "why", "--actor", "0", "--json",
                 "--endpoint", explainer, "--timeout", "2000"},
                log);
    EXPECT_NE(why.Wait(30), 0) << ReadFile(log);
  }
  testing::FrameMutator chunks("fuzz/corpus/wire_envelope", 7);
  ASSERT_FALSE(chunks.empty());
  proto::ExplainEnvelope forged;
  forged.set_protocol_version(1);
  proto::ResourceReport* report = forged.mutable_resource_report();
  report->set_role("learner");
  report->set_pid(1);
  report->set_cpu_percent(9999);
  const std::string forged_report = monitoring::EncodeExplainEnvelope(forged);
  transport::Context keyless;
  EXPECT_TRUE(RefusedAndSilent(&keyless, transport::SocketKind::kSub, weights,
                               {}, "keyless-weights"));
  EXPECT_TRUE(RefusedAndSilent(&keyless, transport::SocketKind::kDealer, replay,
                               {chunks.Next(), chunks.Next()},
                               "keyless-replay"));
  EXPECT_TRUE(RefusedAndSilent(&keyless, transport::SocketKind::kDealer,
                               explainer, {forged_report},
                               "keyless-explainer"));
  // A stranger: a valid CURVE pair the servers were not told about.
  proto::CurveConfig config;
  config.set_server_key_file(run_dir + "/keys/server.key_secret");
  config.set_server_public_key_file(run_dir + "/keys/server.key");
  config.set_client_key_file(run_dir + "/keys/client.key_secret");
  config.set_authorized_clients_dir(run_dir + "/keys/authorized");
  auto settings = transport::LoadCurveSettings(config);
  ASSERT_TRUE(settings.ok() && settings->has_value()) << settings.status();
  transport::CurveSettings stranger = **settings;
  stranger.client = transport::GenerateCurveKeyPair().value();
  transport::Context stranger_context;
  ASSERT_TRUE(stranger_context.UseCurve(stranger).ok());
  EXPECT_TRUE(RefusedAndSilent(&stranger_context, transport::SocketKind::kSub,
                               weights, {}, "stranger-weights"));
  EXPECT_TRUE(RefusedAndSilent(&stranger_context,
                               transport::SocketKind::kDealer, replay,
                               {chunks.Next()}, "stranger-replay"));
  EXPECT_TRUE(RefusedAndSilent(&stranger_context,
                               transport::SocketKind::kDealer, explainer,
                               {forged_report}, "stranger-explainer"));
  for (const char* role : {"replay", "learner", "explainer"}) {
    EXPECT_TRUE(testing::WaitForMatch(run_dir + "/logs/" + role + ".log",
                                      "not in authorized_clients_dir", 10,
                                      &text))
        << role << " did not log the stranger's refusal";
  }

  EXPECT_EQ(script.Stop(SIGTERM, 120), 0) << script.Log();
  const std::string log = ReadFile(dir + "/script.log");
  // Every stored transition is an actor's, and the ledger has no forged row.
  EXPECT_NE(log.find("(balanced)"), std::string::npos) << log;
  EXPECT_NE(log.find(" 0 of them from other streams"), std::string::npos)
      << log;
  const std::string csv = ReadFile(run_dir + "/explainer/resources.csv");
  EXPECT_NE(csv.find(",actor,0,"), std::string::npos) << csv;
  EXPECT_EQ(csv.find(",learner,0,1,"), std::string::npos) << csv;  // pid 1
}

}  // namespace
}  // namespace xgdrl
