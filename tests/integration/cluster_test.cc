// Cluster integration tests: real xgdrl-replay, xgdrl-learner and
// xgdrl-actor processes on loopback (free ports chosen by the servers), the
// smoke preset with short episodes, and the run_local_cluster.sh supervisor.
#include <google/protobuf/util/json_util.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <regex>
#include <set>
#include <sstream>
#include <thread>

#include "proto/accounting.pb.h"
#include "tests/integration/frame_mutator.h"
#include "tests/integration/process.h"
#include "transport/envelope.h"
#include "transport/socket.h"

namespace xgdrl {
namespace {

using std::chrono::milliseconds;
using Process = testing::ChildProcess;
using testing::ReadFile;

constexpr double kStartTimeoutS = 60;  // a loaded 2-core machine

// Overrides shared by every test: 20 agent steps per episode, no learner
// update limit, a tight rate-limiter buffer.
const std::vector<std::string> kSets = {
    "env.max_frames=60", "learner.max_updates=0",
    "replay.samples_per_insert_tolerance=64"};

// Learner progress lines with step >= 20 and step >= 40. A fast learner can
// pass a whole decade between two progress lines (CI: step 36, then 100), so
// these match "at least", never a window such as [4-9][0-9].
const char kStepAtLeast20[] = "step ([2-9][0-9]|[1-9][0-9]{2,}), ";
const char kStepAtLeast40[] = "step ([4-9][0-9]|[1-9][0-9]{2,}), ";

std::string TempDir(const std::string& name) {
  const std::string dir = ::testing::TempDir() + "/xgdrl_cluster_" + name +
                          "_" + std::to_string(getpid());
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

std::vector<std::string> Args(std::string bin, std::vector<std::string> extra,
                              const std::vector<std::string>& sets = kSets) {
  std::vector<std::string> a = {std::move(bin), "--config",
                                "orchestration/configs/smoke.textproto",
                                "--set"};
  a.insert(a.end(), sets.begin(), sets.end());
  a.insert(a.end(), extra.begin(), extra.end());
  return a;
}

// The counts an actor logs when it stops (actor/actor.h).
struct ActorAccount {
  uint64_t transitions = 0;
  uint64_t acknowledged = 0;
  uint64_t unacked = 0;  // held + buffered transitions
};

ActorAccount ParseStopped(const std::string& log) {
  std::smatch m;
  ActorAccount a;
  const std::regex re(
      "stopped: .* transitions ([0-9]+), acknowledged ([0-9]+), .*not "
      "acknowledged: (none|[0-9]+ chunks \\(sequences [0-9]+\\.\\.[0-9]+, "
      "([0-9]+) transitions\\) and ([0-9]+) buffered transitions|0 chunks "
      "and ([0-9]+) buffered transitions)");
  // On the "stopped:" line only: std::regex recurses once per character a
  // `.*` spans, and over a long actor log that overflowed the stack.
  std::string line;
  const size_t at = log.find("stopped: ");
  if (at != std::string::npos) {
    const size_t begin = log.rfind('\n', at);
    const size_t end = log.find('\n', at);
    line = log.substr(
        begin == std::string::npos ? 0 : begin + 1,
        end == std::string::npos ? std::string::npos : end - (begin + 1));
  }
  EXPECT_TRUE(std::regex_search(line, m, re)) << log;
  if (m.empty()) return a;
  a.transitions = std::stoull(m[1]);
  a.acknowledged = std::stoull(m[2]);
  if (m[4].matched) a.unacked = std::stoull(m[4]) + std::stoull(m[5]);
  if (m[6].matched) a.unacked = std::stoull(m[6]);
  return a;
}

class Cluster {
 public:
  explicit Cluster(const std::string& name,
                   std::vector<std::string> sets = kSets)
      : dir_(TempDir(name)), sets_(std::move(sets)) {}

  void StartReplay(std::vector<std::string> extra = {},
                   const std::string& endpoint = "tcp://127.0.0.1:*") {
    extra.insert(extra.begin(), {"--endpoint", endpoint});
    replay_ = std::make_unique<Process>(
        Args(XGDRL_REPLAY_BIN, extra, sets_),
        dir_ + "/replay-" + std::to_string(replay_starts_++) + ".log");
    std::string text;
    auto m = replay_->WaitFor("listening on (\\S+)", kStartTimeoutS, &text);
    ASSERT_TRUE(m) << text;
    replay_endpoint_ = (*m)[1];
  }

  // Binds free ports unless weights/stats endpoints are given.
  void StartLearner(std::vector<std::string> extra = {},
                    const std::string& weights = "tcp://127.0.0.1:*",
                    const std::string& stats = "tcp://127.0.0.1:*") {
    extra.insert(extra.begin(),
                 {"--run-dir", dir_, "--replay", replay_endpoint_, "--weights",
                  weights, "--stats", stats, "--progress-period", "0.5"});
    learner_ = std::make_unique<Process>(
        Args(XGDRL_LEARNER_BIN, extra, sets_),
        dir_ + "/learner-" + std::to_string(learner_starts_++) + ".log");
    std::string text;
    auto m = learner_->WaitFor("weights on ([^,]+), stats on ([^,]+),",
                               kStartTimeoutS, &text);
    ASSERT_TRUE(m) << text;
    weights_endpoint_ = (*m)[1];
    stats_endpoint_ = (*m)[2];
  }

  Process* StartActor(uint32_t id, uint64_t incarnation = 0) {
    actors_.push_back(std::make_unique<Process>(
        Args(XGDRL_ACTOR_BIN,
             {"--actor-id", std::to_string(id), "--incarnation",
              std::to_string(incarnation), "--max-episodes", "0", "--replay",
              replay_endpoint_, "--weights", weights_endpoint_,
              "--learner-stats", stats_endpoint_},
             sets_),
        dir_ + "/actor-" + std::to_string(id) + ".log"));
    return actors_.back().get();
  }

  void SetLearnerEndpoints(const std::string& weights,
                           const std::string& stats) {
    weights_endpoint_ = weights;
    stats_endpoint_ = stats;
  }

  proto::ReplayStats ReplayStats() {
    transport::Context context;
    auto socket =
        transport::Socket::Create(&context, transport::SocketKind::kDealer);
    XG_CHECK(socket.ok() && socket->Connect(replay_endpoint_).ok());
    proto::Envelope request;
    request.set_request_id(1);
    request.mutable_control()->set_command(proto::Control::STATS);
    XG_CHECK(transport::SendEnvelope(&*socket, request).ok());
    auto reply =
        transport::ReceiveEnvelope(&*socket, milliseconds(20000), 64 << 20);
    XG_CHECK(reply.ok() && reply->has_replay_stats()) << reply.status();
    return reply->replay_stats();
  }

  const std::string& dir() const { return dir_; }
  Process* replay() { return replay_.get(); }
  Process* learner() { return learner_.get(); }
  const std::string& replay_endpoint() const { return replay_endpoint_; }
  const std::string& weights_endpoint() const { return weights_endpoint_; }
  const std::string& stats_endpoint() const { return stats_endpoint_; }

 private:
  std::string dir_;
  std::vector<std::string> sets_;
  std::unique_ptr<Process> replay_;
  std::unique_ptr<Process> learner_;
  std::vector<std::unique_ptr<Process>> actors_;
  std::string replay_endpoint_, weights_endpoint_, stats_endpoint_;
  int learner_starts_ = 0;
  int replay_starts_ = 0;
};

// Transitions sent equal transitions stored, per stream; whatever is not
// stored at exit is exactly what the actor reports as unacknowledged; every
// actor receives weights.
TEST(ClusterTest, SentEqualsStoredAndWeightsReachEveryActor) {
  Cluster c("stored");
  ASSERT_NO_FATAL_FAILURE(c.StartReplay());
  ASSERT_NO_FATAL_FAILURE(c.StartLearner());
  Process* a0 = c.StartActor(0, 4);
  Process* a1 = c.StartActor(1, 9);
  std::string text;
  for (Process* a : {a0, a1}) {
    ASSERT_TRUE(a->WaitFor("weights [1-9][0-9]* \\(learner step", 120, &text))
        << text;
    ASSERT_TRUE(a->WaitFor("\\]: episode 0 ", 60, &text)) << text;
  }
  EXPECT_EQ(a0->Stop(SIGTERM, 20), 0);
  EXPECT_EQ(a1->Stop(SIGTERM, 20), 0);
  const proto::ReplayStats stats = c.ReplayStats();
  std::map<uint32_t, proto::ActorCounts> by_actor;
  for (const auto& a : stats.actors()) by_actor[a.actor_id()] = a;
  uint64_t acknowledged = 0;
  for (auto [id, proc, incarnation] :
       {std::tuple{0u, a0, 4u}, std::tuple{1u, a1, 9u}}) {
    const ActorAccount account = ParseStopped(proc->Log());
    EXPECT_GT(account.transitions, 0u);
    EXPECT_EQ(account.transitions, account.acknowledged + account.unacked)
        << proc->Log();
    ASSERT_EQ(by_actor.count(id), 1u);
    EXPECT_EQ(by_actor[id].incarnation(), incarnation);
    EXPECT_EQ(by_actor[id].transitions(), account.acknowledged);
    acknowledged += account.acknowledged;
  }
  EXPECT_EQ(stats.inserts(), acknowledged);
  EXPECT_EQ(c.learner()->Stop(SIGTERM, 30), 0) << c.learner()->Log();
  EXPECT_EQ(c.replay()->Stop(SIGTERM, 30), 0) << c.replay()->Log();
}

// The lap left travels from the actor's simulator through the replay to
// the success network: a learner whose success network takes it (and
// refuses items without it) keeps stepping.
TEST(ClusterTest, TheLapLeftReachesTheSuccessNetwork) {
  std::vector<std::string> sets = kSets;
  sets.insert(
      sets.end(),
      {"learner.success_p.train=true", "learner.success_p.time_input=true",
       "learner.success_p.lap_input=true", "learner.success_p.gamma=1"});
  Cluster c("lap_left", sets);
  ASSERT_NO_FATAL_FAILURE(c.StartReplay());
  ASSERT_NO_FATAL_FAILURE(c.StartLearner());
  Process* actor = c.StartActor(0);
  std::string text;
  ASSERT_TRUE(c.learner()->WaitFor(kStepAtLeast20, 120, &text)) << text;
  EXPECT_EQ(actor->Stop(SIGTERM, 20), 0);
  EXPECT_EQ(c.learner()->Stop(SIGTERM, 30), 0) << c.learner()->Log();
  EXPECT_EQ(c.learner()->Log().find("update rejected"), std::string::npos)
      << c.learner()->Log();
  EXPECT_EQ(c.replay()->Stop(SIGTERM, 30), 0) << c.replay()->Log();
}

// The learner's latest "step N, ... updates/s" progress figure (0: none).
uint64_t LatestLearnerStep(const std::string& log) {
  const std::regex re("step ([0-9]+), [0-9.e+-]+ updates/s");
  uint64_t step = 0;
  for (auto it = std::sregex_iterator(log.begin(), log.end(), re);
       it != std::sregex_iterator(); ++it) {
    step = std::stoull((*it)[1]);
  }
  return step;
}

// Live-socket fuzzing: 1,500 random and mutated frames (from the committed
// wire_envelope fuzz corpus, fixed seed) at the replay and at the learner's
// stats endpoint while an actor trains. Each server then still answers a
// valid request, the learner keeps stepping, and every process exits
// A request each server answers without an error: STATS to the replay, a
// one-step EpisodeStats to the learner's stats endpoint.
proto::Envelope ValidRequest(bool replay, uint64_t request_id,
                             uint32_t actor_id) {
  proto::Envelope e;
  e.set_request_id(request_id);
  if (replay) {
    e.mutable_control()->set_command(proto::Control::STATS);
  } else {
    proto::EpisodeStats* stats = e.mutable_episode_stats();
    stats->set_actor_id(actor_id);
    stats->set_length(1);
    stats->set_frames(3);
    stats->set_tiles_total(300);
    stats->set_epsilon(1.0);
  }
  return e;
}

// cleanly.
TEST(ClusterTest, MutatedFramesAtEveryServerLeaveTrainingRunning) {
  testing::FrameMutator mutator("fuzz/corpus/wire_envelope", 20261216);
  ASSERT_FALSE(mutator.empty());
  Cluster c("live_fuzz");
  ASSERT_NO_FATAL_FAILURE(c.StartReplay());
  ASSERT_NO_FATAL_FAILURE(c.StartLearner());
  Process* actor = c.StartActor(0);
  std::string text;
  ASSERT_TRUE(c.learner()->WaitFor("step [1-9][0-9]*, ", 120, &text)) << text;

  transport::Context context;
  const uint64_t step_before = LatestLearnerStep(c.learner()->Log());
  // A full queue waits for the server (slow under a sanitizer on a loaded
  // machine) instead of failing the send after the default 1 s.
  transport::SocketOptions options;
  options.send_timeout_ms = 30000;
  for (const std::string& endpoint :
       {c.replay_endpoint(), c.stats_endpoint()}) {
    auto socket = transport::Socket::Create(
        &context, transport::SocketKind::kDealer, options);
    ASSERT_TRUE(socket.ok() && socket->Connect(endpoint).ok());
    for (int i = 0; i < 1500; ++i) {
      ASSERT_TRUE(socket->Send(mutator.Next()).ok());
    }
    // Still serving: the reply to a valid request arrives (after whatever
    // the barrage was answered with; bounded in count and time).
    const proto::Envelope valid =
        ValidRequest(endpoint == c.replay_endpoint(), 777777, /*actor_id=*/5);
    ASSERT_TRUE(transport::SendEnvelope(&*socket, valid).ok());
    bool answered = false;
    for (int k = 0; k < 3000 && !answered; ++k) {
      auto reply =
          transport::ReceiveEnvelope(&*socket, milliseconds(20000), 64 << 20);
      if (!reply.ok() &&
          reply.status().code() == StatusCode::kDeadlineExceeded) {
        break;
      }
      answered =
          reply.ok() && reply->request_id() == 777777 && !reply->has_error();
    }
    EXPECT_TRUE(answered) << endpoint;
  }
  // Training goes on: the learner steps past where it was.
  bool stepped = false;
  const auto end = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  while (!stepped && std::chrono::steady_clock::now() < end) {
    stepped = LatestLearnerStep(c.learner()->Log()) > step_before + 5;
    if (!stepped) std::this_thread::sleep_for(milliseconds(100));
  }
  EXPECT_TRUE(stepped) << c.learner()->Log();
  EXPECT_EQ(actor->Stop(SIGTERM, 20), 0) << actor->Log();
  EXPECT_EQ(c.learner()->Stop(SIGTERM, 30), 0) << c.learner()->Log();
  EXPECT_EQ(c.replay()->Stop(SIGTERM, 30), 0) << c.replay()->Log();
}

// A learner stopped and resumed on the same ports continues its step count
// and weights version; the actor, still running, gets the new versions.
TEST(ClusterTest, LearnerResumeContinuesStepsAndWeights) {
  Cluster c("resume");
  ASSERT_NO_FATAL_FAILURE(c.StartReplay());
  ASSERT_NO_FATAL_FAILURE(c.StartLearner());
  Process* actor = c.StartActor(0);
  std::string text;
  ASSERT_TRUE(c.learner()->WaitFor(kStepAtLeast20, 120, &text)) << text;
  ASSERT_EQ(c.learner()->Stop(SIGTERM, 30), 0) << c.learner()->Log();
  std::smatch stopped;
  const std::string log = c.learner()->Log();
  ASSERT_TRUE(std::regex_search(
      log, stopped, std::regex("stopped at step ([0-9]+), weights v([0-9]+)")))
      << log;
  const uint64_t step = std::stoull(stopped[1]);
  const uint64_t version = std::stoull(stopped[2]);

  const std::string weights = c.weights_endpoint(), stats = c.stats_endpoint();
  ASSERT_NO_FATAL_FAILURE(c.StartLearner({"--resume"}, weights, stats));
  auto resumed = c.learner()->WaitFor(
      "resumed from .* at step ([0-9]+), weights version ([0-9]+)", 30, &text);
  ASSERT_TRUE(resumed) << text;
  EXPECT_EQ(std::stoull((*resumed)[1]), step);
  EXPECT_EQ(std::stoull((*resumed)[2]), version);
  // It trains on from there, and the actor switches to a version the
  // resumed learner published (CONFLATE may skip some: any newer one).
  bool switched = false;
  const auto end = std::chrono::steady_clock::now() + std::chrono::seconds(120);
  const std::regex switch_re("weights ([0-9]+) \\(learner step ([0-9]+)\\)");
  while (!switched && std::chrono::steady_clock::now() < end) {
    text = actor->Log();
    for (auto it = std::sregex_iterator(text.begin(), text.end(), switch_re);
         it != std::sregex_iterator(); ++it) {
      if (std::stoull((*it)[1]) > version && std::stoull((*it)[2]) > step) {
        switched = true;
      }
    }
    if (!switched) std::this_thread::sleep_for(milliseconds(100));
  }
  ASSERT_TRUE(switched) << text;
  auto later =
      c.learner()->WaitFor("step ([0-9]+), [0-9.e+-]+ updates/s", 60, &text);
  ASSERT_TRUE(later);
  EXPECT_EQ(actor->Stop(SIGTERM, 20), 0);
  EXPECT_EQ(c.learner()->Stop(SIGTERM, 30), 0) << c.learner()->Log();
  const std::string final_log = c.learner()->Log();
  ASSERT_TRUE(std::regex_search(
      final_log, stopped, std::regex("stopped at step ([0-9]+), weights v")));
  EXPECT_GT(std::stoull(stopped[1]), step);
}

// Garbage and wrong-version envelopes get an INVALID_ARGUMENT ErrorReply and
// a logged line from the replay and the learner's stats ROUTER, which keep
// serving valid requests.
TEST(ClusterTest, MalformedAndWrongVersionMessagesAreRejected) {
  Cluster c("malformed");
  ASSERT_NO_FATAL_FAILURE(c.StartReplay());
  ASSERT_NO_FATAL_FAILURE(c.StartLearner());
  transport::Context context;
  for (const std::string& endpoint :
       {c.replay_endpoint(), c.stats_endpoint()}) {
    auto socket =
        transport::Socket::Create(&context, transport::SocketKind::kDealer);
    ASSERT_TRUE(socket.ok() && socket->Connect(endpoint).ok());
    proto::Envelope wrong;
    wrong.set_protocol_version(99);
    wrong.set_request_id(2);
    wrong.mutable_control()->set_command(proto::Control::STATS);
    for (const std::string& bad :
         {std::string("\xff\xff not a protobuf"), wrong.SerializeAsString()}) {
      ASSERT_TRUE(socket->Send(bad).ok());
      auto reply =
          transport::ReceiveEnvelope(&*socket, milliseconds(20000), 1 << 20);
      ASSERT_TRUE(reply.ok()) << reply.status();
      ASSERT_TRUE(reply->has_error()) << reply->DebugString();
      EXPECT_EQ(reply->error().code(), "INVALID_ARGUMENT");
    }
    // Still serving: a valid request is answered.
    const proto::Envelope ok =
        ValidRequest(endpoint == c.replay_endpoint(), 3, /*actor_id=*/0);
    ASSERT_TRUE(transport::SendEnvelope(&*socket, ok).ok());
    auto reply =
        transport::ReceiveEnvelope(&*socket, milliseconds(20000), 64 << 20);
    ASSERT_TRUE(reply.ok()) << reply.status();
    EXPECT_FALSE(reply->has_error()) << reply->DebugString();
    EXPECT_EQ(reply->request_id(), 3u);
  }
  EXPECT_EQ(c.learner()->Stop(SIGTERM, 30), 0);
  EXPECT_EQ(c.replay()->Stop(SIGTERM, 30), 0);
  const std::string replay_log = ReadFile(c.dir() + "/replay-0.log");
  const std::string learner_log = ReadFile(c.dir() + "/learner-0.log");
  EXPECT_NE(replay_log.find("protocol"), std::string::npos) << replay_log;
  EXPECT_NE(learner_log.find("protocol"), std::string::npos) << learner_log;
}

// A replay stopped with SIGTERM (checkpoint) and restarted on its port with
// --restore loses nothing: the running actor reconnects, resends what was
// not acknowledged, and the restored stream counts equal the actor's.
TEST(ClusterTest, ActorSurvivesAReplayRestart) {
  std::vector<std::string> sets = kSets;
  sets.push_back("replay.samples_per_insert=0");  // no learner in this test
  Cluster c("replay_restart", sets);
  const std::string checkpoint = c.dir() + "/replay.ckpt";
  ASSERT_NO_FATAL_FAILURE(c.StartReplay({"--checkpoint", checkpoint}));
  const std::string endpoint = c.replay_endpoint();

  // No learner: this test's own PUB and ROUTER stand in for its sockets.
  transport::Context context;
  auto pub = transport::Socket::Create(&context, transport::SocketKind::kPub);
  auto stats_router =
      transport::Socket::Create(&context, transport::SocketKind::kRouter);
  ASSERT_TRUE(pub.ok() && pub->Bind("tcp://127.0.0.1:*").ok());
  ASSERT_TRUE(stats_router.ok() &&
              stats_router->Bind("tcp://127.0.0.1:*").ok());
  c.SetLearnerEndpoints(*pub->LastEndpoint(), *stats_router->LastEndpoint());
  Process* actor = c.StartActor(0);
  std::string text;
  ASSERT_TRUE(actor->WaitFor("\\]: episode 0 ", 60, &text)) << text;
  ASSERT_EQ(c.replay()->Stop(SIGTERM, 30), 0) << c.replay()->Log();
  ASSERT_NO_FATAL_FAILURE(c.StartReplay(
      {"--checkpoint", checkpoint, "--restore", checkpoint}, endpoint));
  // Three more episodes than now: the stopping replay serves the actor for
  // up to 5 s of its drain, so episodes logged so far may predate the
  // restart, and three episodes outgrow the actor's unacked window, which
  // only acks from the restored replay free.
  const int episodes = testing::CountOf(actor->Log(), "]: episode ");
  ASSERT_TRUE(
      testing::WaitForCount(actor->log_path(), "]: episode ", episodes + 3, 60))
      << actor->Log();
  ASSERT_EQ(actor->Stop(SIGTERM, 20), 0);
  const ActorAccount account = ParseStopped(actor->Log());
  EXPECT_EQ(account.unacked, 0u) << actor->Log();
  EXPECT_EQ(account.acknowledged, account.transitions);
  const proto::ReplayStats stats = c.ReplayStats();
  ASSERT_EQ(stats.actors_size(), 1);
  EXPECT_EQ(stats.actors(0).transitions(), account.acknowledged);
  EXPECT_NE(actor->Log().find("lost by replay 0"), std::string::npos);
  EXPECT_EQ(c.replay()->Stop(SIGTERM, 30), 0);
}

// With 1 and with 3 actors the replay keeps samples/inserts within the
// configured error buffer of samples_per_insert (smoke: 4, buffer 64).
class RateLimiterTest : public ::testing::TestWithParam<int> {};

TEST_P(RateLimiterTest, HoldsTheRatioWhateverTheActorCount) {
  Cluster c("ratio" + std::to_string(GetParam()));
  ASSERT_NO_FATAL_FAILURE(c.StartReplay());
  ASSERT_NO_FATAL_FAILURE(c.StartLearner());
  std::vector<Process*> actors;
  for (int i = 0; i < GetParam(); ++i) actors.push_back(c.StartActor(i));
  std::string text;
  ASSERT_TRUE(c.learner()->WaitFor(kStepAtLeast40, 120, &text)) << text;
  const proto::ReplayStats stats = c.ReplayStats();
  const double spi = 4, min_size = 32, buffer = 64, chunk = 10;
  const double error =
      double(stats.inserts()) * spi - double(stats.samples()) - spi * min_size;
  EXPECT_LE(error, buffer + spi * chunk) << stats.DebugString();
  EXPECT_GE(error, -buffer) << stats.DebugString();
  EXPECT_GT(stats.samples(), 0u);
  for (Process* a : actors) EXPECT_EQ(a->Stop(SIGTERM, 20), 0);
  EXPECT_EQ(c.learner()->Stop(SIGTERM, 30), 0);
}

INSTANTIATE_TEST_SUITE_P(Actors, RateLimiterTest, ::testing::Values(1, 3));

std::string Pgrep(const std::string& pattern) {
  // "[x]yz" matches "xyz" but not the shell running this pgrep.
  const std::string bracketed =
      "[" + pattern.substr(0, 1) + "]" + pattern.substr(1);
  std::string out;
  FILE* p = popen(("pgrep -f '" + bracketed + "'").c_str(), "r");
  if (p == nullptr) return "popen failed";
  char buf[256];
  while (fgets(buf, sizeof(buf), p) != nullptr) out += buf;
  pclose(p);
  return out;
}

// The pid in the script's RUN_DIR/NAME.pid once it names a process other
// than `other` (0: any), or -1 after timeout_s. The script writes the file
// after it spawns the process, which may already be logging by then.
pid_t WaitForPidFile(const std::string& path, pid_t other, double timeout_s) {
  const auto end = std::chrono::steady_clock::now() +
                   std::chrono::milliseconds(int64_t(timeout_s * 1000));
  while (std::chrono::steady_clock::now() < end) {
    const std::string text = ReadFile(path);
    char* rest = nullptr;
    const long pid = std::strtol(text.c_str(), &rest, 10);
    if (rest != text.c_str() && pid > 0 && pid != other) return pid_t(pid);
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return -1;
}

// run_local_cluster.sh on this build's binaries: smoke preset, 2 actors,
// 240 s, progress every 2 s, kSets (further --set values may be appended).
std::vector<std::string> ScriptArgs(const std::string& run_dir) {
  const std::string build_dir =
      std::filesystem::path(XGDRL_ACTOR_BIN).parent_path().parent_path();
  setenv("XGDRL_BUILD_DIR", build_dir.c_str(), 1);
  std::vector<std::string> args = testing::ClusterScriptArgs(
      run_dir, 240, {"--progress-period", "2", "--set"});
  args.insert(args.end(), kSets.begin(), kSets.end());
  return args;
}

// The run's transition accounting (RUN_DIR/accounting.json, written in the
// script's summary).
proto::RunAccounting ReadAccounting(const std::string& run_dir) {
  proto::RunAccounting account;
  const std::string json = ReadFile(run_dir + "/accounting.json");
  EXPECT_TRUE(google::protobuf::util::JsonStringToMessage(json, &account).ok())
      << json;
  return account;
}

// No episode number appears twice in episodes.csv; returns how many.
size_t ExpectEpisodesOnce(const std::string& run_dir) {
  std::istringstream lines(ReadFile(run_dir + "/episodes.csv"));
  std::string row;
  std::getline(lines, row);  // header
  std::set<std::string> episodes;
  while (std::getline(lines, row)) {
    const std::string episode = row.substr(0, row.find(','));
    EXPECT_TRUE(episodes.insert(episode).second) << "episode " << episode;
  }
  return episodes.size();
}

// Chaos (issue "Reliability"): every role is SIGKILLed in turn during a run
// (an actor, the replay, the learner, the explainer, the other actor). Each
// is restarted on its old endpoint, the replay from its checkpoint and
// chunk log, the learner from its checkpoint; episodes go on being counted,
// none twice; every transition is accounted for (produced = stored + lost at
// the kills, nothing lost at the stop); a stop leaves no process; and the
// resumed run reaches an episode budget by itself.
TEST(ClusterScriptTest, ChaosKillsEveryRoleInTurnAndEveryTransitionIsCounted) {
  const std::string dir = TempDir("chaos");
  const std::string run_dir = dir + "/run";
  std::vector<std::string> args = ScriptArgs(run_dir);
  args.push_back("learner.checkpoint_period_s=2");
  auto script = std::make_unique<Process>(args, dir + "/script.log");
  std::string text;
  const std::string logs = run_dir + "/logs/";
  ASSERT_TRUE(testing::WaitForMatch(logs + "actor-0.log", "\\]: episode 1 ",
                                    120, &text))
      << script->Log();
  auto kill_and_await = [&](const std::string& role, const std::string& ready) {
    const pid_t victim = WaitForPidFile(run_dir + "/" + role + ".pid", 0, 10);
    ASSERT_GT(victim, 0) << role;
    const int ready_before =
        testing::CountOf(ReadFile(logs + role + ".log"), ready);
    ASSERT_EQ(kill(victim, SIGKILL), 0);
    ASSERT_TRUE(script->WaitFor(role + " \\(pid " + std::to_string(victim) +
                                    "\\) exited with status 137; restarting",
                                30, &text))
        << text;
    // The new incarnation is up: its log has one more "ready" line.
    ASSERT_TRUE(testing::WaitForCount(logs + role + ".log", ready,
                                      ready_before + 1, 60))
        << ReadFile(logs + role + ".log");
  };
  kill_and_await("actor-0", "]: actor 0 incarnation ");
  kill_and_await("replay", "listening on ");
  // Its chunk log gave the new replay the acknowledged transitions back.
  EXPECT_TRUE(std::regex_search(ReadFile(logs + "replay.log"),
                                std::regex("[1-9][0-9]* chunks re-inserted")))
      << ReadFile(logs + "replay.log");
  // Once the learner has checkpointed (every 2 s), it resumes from that.
  ASSERT_TRUE(testing::WaitForFile(run_dir + "/learner.ckpt", 30));
  kill_and_await("learner", "weights on ");
  EXPECT_NE(ReadFile(logs + "learner.log").find("resumed from"),
            std::string::npos);
  if (std::filesystem::exists(run_dir + "/explainer.pid")) {
    kill_and_await("explainer", "listening on ");
  }
  kill_and_await("actor-1", "]: actor 1 incarnation ");
  // Episodes are counted again: the resumed learner appends to episodes.csv.
  const std::string csv = run_dir + "/episodes.csv";
  const int rows = testing::CountOf(ReadFile(csv), "\n");
  ASSERT_TRUE(testing::WaitForCount(csv, "\n", rows + 3, 90)) << script->Log();
  EXPECT_EQ(script->Stop(SIGINT, 120), 0) << script->Log();
  EXPECT_TRUE(std::regex_search(
      script->Log(), std::regex("other restarts +replay 1, learner 1")))
      << script->Log();
  EXPECT_TRUE(
      std::regex_search(script->Log(), std::regex("actor restarts +1 1 ")))
      << script->Log();
  EXPECT_EQ(Pgrep(run_dir), "");
  // The resumed learner numbered on after the episodes it had counted since
  // its checkpoint: no episode appears twice.
  const size_t episodes = ExpectEpisodesOnce(run_dir);
  EXPECT_GT(episodes, 3u);

  proto::RunAccounting account = ReadAccounting(run_dir);
  EXPECT_TRUE(account.balanced()) << script->Log();
  EXPECT_EQ(account.incarnations_size(), 4);  // two per actor
  EXPECT_GT(account.stored(), 0u);
  EXPECT_EQ(account.produced(), account.stored() + account.lost());
  EXPECT_EQ(account.lost_at_kills().lost_by_replay(), 0u);  // the chunk log
  EXPECT_EQ(account.lost_at_stops().total(), 0u) << script->Log();
  EXPECT_NE(script->Log().find("(balanced)"), std::string::npos)
      << script->Log();

  // Resumed with an episode budget, the run ends by itself, and the
  // accounting still balances over both parts.
  const auto duration = std::find(args.begin(), args.end(), "--duration");
  ASSERT_NE(duration, args.end());
  *duration = "--episodes";
  *(duration + 1) = std::to_string(episodes + 6);
  script = std::make_unique<Process>(args, dir + "/script-1.log");
  EXPECT_EQ(script->Wait(180), 0) << script->Log();
  EXPECT_NE(script->Log().find("episodes)"), std::string::npos)
      << script->Log();
  EXPECT_GE(ExpectEpisodesOnce(run_dir), episodes + 6);
  EXPECT_EQ(Pgrep(run_dir), "");
  const proto::RunAccounting resumed = ReadAccounting(run_dir);
  EXPECT_TRUE(resumed.balanced()) << script->Log();
  EXPECT_EQ(resumed.incarnations_size(), 6);
  EXPECT_GT(resumed.produced(), account.produced());
  EXPECT_EQ(resumed.lost_at_stops().total(), 0u) << script->Log();
}

// run_local_cluster.sh: a SIGKILLed actor is restarted with a new
// incarnation while the other goes on; Ctrl-C stops everything (no process
// left behind) and a second run in the same directory resumes.
TEST(ClusterScriptTest, RestartsAKilledActorStopsCleanlyAndResumes) {
  const std::string dir = TempDir("script");
  const std::string run_dir = dir + "/run";
  std::vector<std::string> args = ScriptArgs(run_dir);
  auto script = std::make_unique<Process>(args, dir + "/script-0.log");
  std::string text;
  const std::string a0 = run_dir + "/logs/actor-0.log";
  const std::string a1 = run_dir + "/logs/actor-1.log";
  ASSERT_TRUE(testing::WaitForMatch(a0, "\\]: episode 0 ", 120, &text))
      << script->Log();
  ASSERT_TRUE(testing::WaitForMatch(a1, "\\]: episode 0 ", 60, &text));
  auto banner = script->WaitFor("replay +tcp://127.0.0.1:([0-9]+)", 5, &text);
  ASSERT_TRUE(banner) << text;
  const std::string replay_port = (*banner)[1];

  const pid_t victim = WaitForPidFile(run_dir + "/actor-0.pid", 0, 10);
  ASSERT_GT(victim, 0);
  // Literal counts, not a regex spanning the log: std::regex recurses once
  // per character a [\s\S]* spans, and a fast learner's actor log grows
  // long enough to overflow the stack.
  const int a1_before = testing::CountOf(ReadFile(a1), "]: episode ");
  ASSERT_EQ(kill(victim, SIGKILL), 0);
  // The new incarnation's first episode (the killed one logged the first).
  ASSERT_TRUE(testing::WaitForCount(a0, "]: episode 0 ", 2, 60))
      << ReadFile(a0);
  ASSERT_TRUE(testing::WaitForCount(a1, "]: episode ", a1_before + 1, 60));
  EXPECT_GT(WaitForPidFile(run_dir + "/actor-0.pid", victim, 10), 0);

  EXPECT_EQ(script->Stop(SIGINT, 120), 0) << script->Log();
  const std::string summary = script->Log();
  EXPECT_NE(summary.find("actor-0 (pid " + std::to_string(victim) +
                         ") exited with status 137; restarting it in 1s"),
            std::string::npos)
      << summary;
  EXPECT_TRUE(std::regex_search(summary, std::regex("actor restarts +1 0")))
      << summary;
  EXPECT_NE(summary.find("peak memory"), std::string::npos);
  EXPECT_EQ(Pgrep(run_dir), "");
  EXPECT_EQ(Pgrep("127.0.0.1:" + replay_port), "");
  // The killed incarnation's transitions are accounted for; the stop lost
  // none (the replay stores a stopping actor's chunks past its limiter).
  const proto::RunAccounting account = ReadAccounting(run_dir);
  EXPECT_TRUE(account.balanced()) << summary;
  EXPECT_EQ(account.incarnations_size(), 3);
  EXPECT_EQ(account.lost_at_stops().total(), 0u) << summary;

  // The same run directory resumes the learner and the replay.
  *std::find(args.begin(), args.end(), "240") = "5";  // --duration 5
  script = std::make_unique<Process>(args, dir + "/script-1.log");
  EXPECT_EQ(script->Wait(180), 0) << script->Log();
  EXPECT_NE(script->Log().find("(resumed: "), std::string::npos)
      << script->Log();
  EXPECT_NE(ReadFile(run_dir + "/logs/learner.log").find("resumed from"),
            std::string::npos);
  const std::string replay_log = ReadFile(run_dir + "/logs/replay.log");
  EXPECT_NE(replay_log.find("restored"), std::string::npos);
  // The resumed processes talk to the new replay (free ports differ between
  // runs; the logs are appended to, so stale endpoints must not be reused).
  auto resumed_banner =
      script->WaitFor("replay +(tcp://127.0.0.1:[0-9]+)", 5, &text);
  ASSERT_TRUE(resumed_banner) << text;
  const std::string new_replay = (*resumed_banner)[1];
  const size_t listening = replay_log.rfind("listening on ");
  ASSERT_NE(listening, std::string::npos);
  EXPECT_EQ(replay_log.substr(listening + 13, new_replay.size() + 1),
            new_replay + "\n")
      << "the banner names an endpoint the new replay does not bind";
  const std::string learner_log = ReadFile(run_dir + "/logs/learner.log");
  const size_t last_start = learner_log.rfind("starting: ");
  ASSERT_NE(last_start, std::string::npos);
  EXPECT_NE(learner_log.find("--replay " + new_replay, last_start),
            std::string::npos)
      << learner_log.substr(last_start);
  EXPECT_EQ(Pgrep(run_dir), "");

  // A run that already has its episodes is left untouched (no process
  // starts, so no update is added).
  const auto duration = std::find(args.begin(), args.end(), "--duration");
  *duration = "--episodes";
  *(duration + 1) = "1";
  script = std::make_unique<Process>(args, dir + "/script-2.log");
  EXPECT_EQ(script->Wait(60), 0) << script->Log();
  EXPECT_NE(script->Log().find("nothing to do"), std::string::npos)
      << script->Log();
  EXPECT_EQ(ReadFile(run_dir + "/logs/learner.log"), learner_log);
}

// A preset budget (learner.max_wall_time_s) ends the run by itself, with
// no --episodes or --duration; periodic validation scores the learner's
// checkpoints and keeps the best as best.ckpt, also after the final one; a
// new best is confirmed on more seeds (validation.confirm_episodes), and
// best.ckpt is the Q ensemble of the two best (validation.ensemble_size);
// XGDRL_VALIDATION_KEEP_DIR keeps every scored checkpoint, none twice.
TEST(ClusterScriptTest, BudgetEndsTheRunAndTheBestValidatedCheckpointIsKept) {
  const std::string dir = TempDir("budget");
  const std::string run_dir = dir + "/run";
  const std::string keep_dir = dir + "/kept";
  const std::string build_dir =
      std::filesystem::path(XGDRL_ACTOR_BIN).parent_path().parent_path();
  setenv("XGDRL_BUILD_DIR", build_dir.c_str(), 1);
  setenv("XGDRL_VALIDATION_KEEP_DIR", keep_dir.c_str(), 1);
  std::vector<std::string> args = {"/bin/bash",
                                   "orchestration/run_local_cluster.sh",
                                   "--no-build",
                                   "--actors",
                                   "1",
                                   "--config",
                                   "orchestration/configs/smoke.textproto",
                                   "--run-dir",
                                   run_dir,
                                   "--progress-period",
                                   "2",
                                   "--set"};
  args.insert(args.end(), kSets.begin(), kSets.end());
  for (const char* set :
       {"learner.max_wall_time_s=20", "learner.checkpoint_period_s=4",
        "validation.every_s=5", "validation.episodes=1",
        "validation.seed_base=2000000", "validation.confirm_episodes=1",
        "validation.ensemble_size=2"}) {
    args.push_back(set);
  }
  Process script(args, dir + "/script.log");
  const int exit_code = script.Wait(240);
  unsetenv("XGDRL_VALIDATION_KEEP_DIR");
  EXPECT_EQ(exit_code, 0) << script.Log();
  const std::string log = script.Log();
  EXPECT_NE(log.find("the learner reached its budget"), std::string::npos)
      << log;
  EXPECT_NE(log.find("validation every 5s, 1 seeds from 2000000 (a new best "
                     "confirmed on 1 more), the best 2 as a Q ensemble"),
            std::string::npos)
      << log;
  EXPECT_NE(log.find("validation       best "), std::string::npos) << log;
  EXPECT_TRUE(std::filesystem::exists(run_dir + "/best.ckpt"));
  // One row per validation, the final checkpoint's included. A row that
  // beats the best score so far (more laps, or as many and a higher mean)
  // on its one seed is confirmed on one more, and its score is the mean of
  // the two; exactly the rows whose score beats the best so far are best.
  std::istringstream rows(ReadFile(run_dir + "/validation.csv"));
  std::string line;
  std::getline(rows, line);
  EXPECT_EQ(line,
            "unix_time_s,learner_step,return_mean,lap_finish_rate,best,"
            "confirm_episodes,score_return_mean,score_lap_finish_rate");
  int n = 0;
  double best = -1e300, best_laps = -1;
  std::set<std::string> steps;
  std::map<std::string, int> step_rows;
  std::string best_step;
  auto beats = [&](double laps, double mean) {
    return laps > best_laps || (laps == best_laps && mean > best);
  };
  while (std::getline(rows, line)) {
    std::vector<std::string> cells;
    std::stringstream cell(line);
    for (std::string c; std::getline(cell, c, ',');) cells.push_back(c);
    ASSERT_EQ(cells.size(), 8u) << line;
    const double mean = std::stod(cells[2]), laps = std::stod(cells[3]);
    const double score_mean = std::stod(cells[6]);
    const double score_laps = std::stod(cells[7]);
    EXPECT_EQ(cells[5], beats(laps, mean) ? "1" : "0") << line;
    if (cells[5] == "0") {
      EXPECT_EQ(score_mean, mean) << line;
      EXPECT_EQ(score_laps, laps) << line;
    } else {  // the second seed's lap is 0 or 1 of 1
      const double second_laps = 2 * score_laps - laps;
      EXPECT_TRUE(std::abs(second_laps) < 1e-9 ||
                  std::abs(second_laps - 1) < 1e-9)
          << line;
    }
    const bool better = beats(score_laps, score_mean);
    EXPECT_EQ(cells[4], better ? "1" : "0") << line;
    if (better) best = score_mean, best_laps = score_laps, best_step = cells[1];
    EXPECT_TRUE(
        std::filesystem::exists(keep_dir + "/step-" + cells[1] + ".ckpt"))
        << line;
    steps.insert(cells[1]);
    ++step_rows[cells[1]];
    ++n;
  }
  EXPECT_GE(n, 2);
  // best.ckpt is the Q ensemble of validation/top/ (validation.ensemble_size
  // 2), whose first entry is the last best row's checkpoint (its kept hard
  // link, unless a later checkpoint of the same step, a stalled learner,
  // took the name); with two entries it holds one more Q-network.
  std::istringstream top(ReadFile(run_dir + "/validation/top/top.csv"));
  std::vector<std::vector<std::string>> entries;
  for (std::string entry; std::getline(top, entry);) {
    std::vector<std::string> cells;
    std::stringstream cell(entry);
    for (std::string c; std::getline(cell, c, ',');) cells.push_back(c);
    ASSERT_EQ(cells.size(), 4u) << entry;
    entries.push_back(cells);
  }
  ASSERT_GE(entries.size(), 1u);
  EXPECT_LE(entries.size(), 2u);
  EXPECT_EQ(entries[0][1], best_step);
  if (step_rows[best_step] == 1) {
    EXPECT_TRUE(std::filesystem::equivalent(
        run_dir + "/validation/top/row-" + entries[0][0] + ".ckpt",
        keep_dir + "/step-" + best_step + ".ckpt"));
  }
  const auto best_size = std::filesystem::file_size(run_dir + "/best.ckpt");
  const auto first_size = std::filesystem::file_size(
      run_dir + "/validation/top/row-" + entries[0][0] + ".ckpt");
  if (entries.size() == 1) {
    EXPECT_EQ(best_size, first_size);
  } else {
    EXPECT_GT(best_size, first_size);
  }
  EXPECT_EQ(static_cast<size_t>(
                std::distance(std::filesystem::directory_iterator(keep_dir),
                              std::filesystem::directory_iterator())),
            steps.size());
  // The final checkpoint was scored, so scoring again adds no row.
  const std::string csv = ReadFile(run_dir + "/validation.csv");
  Process again({"/bin/bash", "orchestration/validate_checkpoint.sh", run_dir,
                 "1", "2000000"},
                dir + "/again.log");
  EXPECT_EQ(again.Wait(60), 0) << again.Log();
  EXPECT_EQ(ReadFile(run_dir + "/validation.csv"), csv);
  EXPECT_EQ(Pgrep(run_dir), "");

  // A validation.csv from before the score columns gets them (its rows
  // scored by their validation columns), and its best row still counts:
  // no checkpoint beats every lap at 1000.
  const std::string old_dir = dir + "/old";
  std::filesystem::create_directories(old_dir);
  std::filesystem::copy_file(run_dir + "/learner.ckpt",
                             old_dir + "/learner.ckpt");
  {
    std::ofstream old(old_dir + "/validation.csv");
    old << "unix_time_s,learner_step,return_mean,lap_finish_rate,best\n"
        << "1,7,1000,1,1\n";
  }
  Process upgrade({"/bin/bash", "orchestration/validate_checkpoint.sh", old_dir,
                   "1", "2000000", "1"},
                  dir + "/upgrade.log");
  EXPECT_EQ(upgrade.Wait(60), 0) << upgrade.Log();
  std::istringstream upgraded(ReadFile(old_dir + "/validation.csv"));
  std::getline(upgraded, line);
  EXPECT_EQ(line,
            "unix_time_s,learner_step,return_mean,lap_finish_rate,best,"
            "confirm_episodes,score_return_mean,score_lap_finish_rate");
  std::getline(upgraded, line);
  EXPECT_EQ(line, "1,7,1000,1,1,0,1000,1");
  std::getline(upgraded, line);
  std::vector<std::string> cells;
  std::stringstream cell(line);
  for (std::string c; std::getline(cell, c, ',');) cells.push_back(c);
  ASSERT_EQ(cells.size(), 8u) << line;
  EXPECT_EQ(cells[4], "0") << line;  // not best,
  EXPECT_EQ(cells[5], "0") << line;  // and not confirmed either
  EXPECT_FALSE(std::filesystem::exists(old_dir + "/best.ckpt"));
}

}  // namespace
}  // namespace xgdrl
