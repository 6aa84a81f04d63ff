// Real xgdrl-replay and xgdrl-learner processes on loopback: a tiny
// deterministic MDP whose frames encode the state id is fed to the replay.
// One test per behaviour: the stats endpoint against bad input; then, on one
// shared training run, increasing weights versions, Q and P close to the
// analytic values, the configuration in the checkpoint, and a resume while
// the replay is down.
#include <gtest/gtest.h>
#include <signal.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "learner/checkpoint.h"
#include "learner/update_core.h"
#include "nn/io/proto_convert.h"
#include "tests/learner/test_config.h"
#include "tests/util/child_process.h"
#include "transport/envelope.h"
#include "transport/frame_codec.h"
#include "transport/socket.h"

namespace xgdrl::learner {
namespace {

#ifndef XGDRL_TEST_TIME_SCALE
#define XGDRL_TEST_TIME_SCALE 1
#endif
// Sanitized builds run several times slower: their deadlines stretch.
constexpr int kTimeScale = XGDRL_TEST_TIME_SCALE;

using std::chrono::milliseconds;
using Subprocess = xgdrl::testing::ChildProcess;
using xgdrl::testing::TokenAfter;

constexpr int kStates = 3;      // s0 -> s1 -> s2 -> end
constexpr float kGamma = 0.9f;  // learner.gamma in the test config

// State s: a bright vertical band in column block s; the end state is gray.
std::vector<uint8_t> StateFrame(int s) {
  const uint32_t n = testing::kFrameSize;
  std::vector<uint8_t> px(n * n, s == kStates ? 128 : 0);
  if (s < kStates) {
    for (uint32_t y = 0; y < n; ++y) {
      for (uint32_t x = 12 * s; x < 12 * (s + 1u); ++x) px[y * n + x] = 255;
    }
  }
  return px;
}

// Every (state, action) once: action 0 pays 1, action 1 pays 0; both move
// on; the step out of s2 ends the episode, finishing the lap with action 0.
proto::TransitionChunk MdpChunk(uint64_t sequence) {
  proto::TransitionChunk chunk;
  chunk.set_actor_id(0);
  chunk.set_incarnation(1);
  chunk.set_sequence(sequence);
  for (int s = 0; s <= kStates; ++s) {
    proto::Frame* f = chunk.add_frames();
    const auto px = StateFrame(s);
    EXPECT_TRUE(transport::EncodeGrayFrame(px.data(), testing::kFrameSize,
                                           testing::kFrameSize,
                                           proto::FRAME_PNG_GRAY8, 3, f)
                    .ok());
    f->set_frame_id(s);
  }
  for (int s = 0; s < kStates; ++s) {
    for (int a = 0; a < 2; ++a) {
      proto::Transition* t = chunk.add_transitions();
      t->add_obs_frame_ids(s);
      t->add_obs_frame_ids(s);
      t->add_next_obs_frame_ids(s + 1);
      t->add_next_obs_frame_ids(s + 1);
      t->set_action(a);
      t->set_reward(a == 0 ? 1.0f : 0.0f);
      t->set_terminal(s == kStates - 1);
      t->set_lap_finished(s == kStates - 1 && a == 0);
      t->set_episode(static_cast<uint32_t>(sequence));
      t->set_step(s);
    }
  }
  return chunk;
}

// Q*(s, a) = r(a) + gamma * max Q*(s + 1) with Q*(s2, .) = (1, 0).
float AnalyticQ(int s, int a) {
  float next_max = 0;
  for (int k = kStates - 1; k > s; --k) next_max = 1.0f + kGamma * next_max;
  return (a == 0 ? 1.0f : 0.0f) + (s == kStates - 1 ? 0.0f : kGamma * next_max);
}

std::vector<float> StateStack(int s) {
  const auto px = StateFrame(s);
  std::vector<float> stack;
  for (int k = 0; k < 2; ++k) {
    for (uint8_t p : px) stack.push_back(p / 255.0f);
  }
  return stack;
}

std::string WriteConfig(const std::string& dir) {
  const std::string path = dir + "/learner_test.textproto";
  std::ofstream(path) << testing::TestConfigText();
  return path;
}

class Client {
 public:
  Client(transport::Context* context, transport::SocketKind kind,
         const std::string& endpoint) {
    auto s = transport::Socket::Create(context, kind);
    XG_CHECK(s.ok()) << s.status();
    socket_ = std::make_unique<transport::Socket>(std::move(s).value());
    XG_CHECK(socket_->Connect(endpoint).ok());
  }
  transport::Socket* socket() { return socket_.get(); }
  proto::Envelope Call(proto::Envelope request) {
    request.set_request_id(++id_);
    XG_CHECK(transport::SendEnvelope(socket_.get(), request).ok());
    return Receive();
  }
  proto::Envelope CallRaw(const std::string& bytes) {
    XG_CHECK(socket_->Send(bytes).ok());
    return Receive();
  }

 private:
  proto::Envelope Receive() {
    auto reply =
        transport::ReceiveEnvelope(socket_.get(), milliseconds(5000), 64 << 20);
    XG_CHECK(reply.ok()) << reply.status();
    return *reply;
  }
  std::unique_ptr<transport::Socket> socket_;
  uint64_t id_ = 0;
};

void FeedReplay(transport::Context* context, const std::string& endpoint,
                int chunks) {
  Client replay(context, transport::SocketKind::kDealer, endpoint);
  for (int c = 0; c < chunks; ++c) {
    proto::Envelope request;
    *request.mutable_transition_chunk() = MdpChunk(c);
    const proto::Envelope reply = replay.Call(request);
    ASSERT_TRUE(reply.has_chunk_ack()) << reply.DebugString();
    ASSERT_EQ(reply.chunk_ack().result(), proto::ChunkAck::STORED);
  }
}

// Receives WeightsUpdates until one satisfies `done` (or the deadline).
std::optional<proto::WeightsUpdate> ReceiveWeightsUntil(
    transport::Socket* sub, milliseconds timeout,
    std::vector<uint64_t>* versions,
    const std::function<bool(const proto::WeightsUpdate&)>& done) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (std::chrono::steady_clock::now() < deadline) {
    auto env = transport::ReceiveEnvelope(sub, milliseconds(200), 64 << 20);
    if (!env.ok()) continue;
    if (!env->has_weights()) continue;
    if (versions->empty() || versions->back() != env->weights().version()) {
      versions->push_back(env->weights().version());
    }
    if (done(env->weights())) return env->weights();
  }
  return std::nullopt;
}

std::vector<float> Params(nn::Network& net) {
  auto p = net.flat_params();
  return std::vector<float>(p.data(), p.data() + p.size());
}

std::vector<uint64_t> LossSteps(const std::string& path, int* headers) {
  std::ifstream in(path);
  std::string line;
  std::vector<uint64_t> steps;
  *headers = 0;
  while (std::getline(in, line)) {
    if (line.rfind("step,", 0) == 0) {
      ++*headers;
      continue;
    }
    steps.push_back(std::stoull(line.substr(0, line.find(','))));
  }
  return steps;
}

// A replay fed with the MDP and a learner on it, in `dir`.
struct Cluster {
  std::unique_ptr<Subprocess> replay, learner;
  std::string replay_ep, weights_ep, stats_ep;
};

Cluster StartCluster(transport::Context* context, const std::string& dir,
                     const std::string& config) {
  Cluster c;
  c.replay = std::make_unique<Subprocess>(std::vector<std::string>{
      XGDRL_REPLAY_BIN, "--config", config, "--endpoint", "tcp://127.0.0.1:*"});
  auto line = c.replay->ReadLineWith("listening on", milliseconds(10000));
  XG_CHECK(line.has_value()) << "the replay did not start";
  c.replay_ep = TokenAfter(*line, "listening on ");
  FeedReplay(context, c.replay_ep, 4);
  c.learner = std::make_unique<Subprocess>(std::vector<std::string>{
      XGDRL_LEARNER_BIN, "--config", config, "--replay", c.replay_ep,
      "--run-dir", dir, "--progress-period", "1000"});
  line = c.learner->ReadLineWith("weights on", milliseconds(10000));
  XG_CHECK(line.has_value()) << "the learner did not start";
  c.weights_ep = TokenAfter(*line, "weights on ");
  c.stats_ep = TokenAfter(*line, "stats on ");
  return c;
}

std::string FreshDir(const std::string& name) {
  const std::string dir = ::testing::TempDir() + "/learner_process_test_" +
                          name + "_" + std::to_string(::getpid());
  std::filesystem::remove_all(dir);
  XG_CHECK(std::filesystem::create_directories(dir));
  return dir;
}

transport::Socket Subscribe(transport::Context* context,
                            const std::string& weights_ep) {
  transport::SocketOptions options;
  options.max_message_bytes = 64 << 20;
  auto sub =
      transport::Socket::Create(context, transport::SocketKind::kSub, options);
  XG_CHECK(sub.ok());
  XG_CHECK(sub->Connect(weights_ep).ok());
  return std::move(sub).value();
}

// Malformed and invalid stats get an ErrorReply; a valid episode is counted
// once; a peer without the run's control token (none is configured here)
// can neither stop nor checkpoint the learner.
TEST(LearnerProcessTest, TheStatsEndpointRejectsBadInputAndCountsOnce) {
  const std::string dir = FreshDir("stats");
  transport::Context context;
  Cluster c = StartCluster(&context, dir, WriteConfig(dir));
  Client stats(&context, transport::SocketKind::kDealer, c.stats_ep);
  proto::Envelope reply = stats.CallRaw("\xff\x01garbage");
  EXPECT_TRUE(reply.has_error());
  proto::Envelope wrong_version;
  wrong_version.set_protocol_version(99);
  wrong_version.mutable_episode_stats()->set_length(3);
  reply = stats.CallRaw(wrong_version.SerializeAsString());
  EXPECT_TRUE(reply.has_error());
  proto::Envelope bad;
  bad.mutable_episode_stats()->set_length(5);
  bad.mutable_episode_stats()->set_epsilon(2.0);
  reply = stats.Call(bad);
  ASSERT_TRUE(reply.has_error());
  EXPECT_EQ(reply.error().code(), "INVALID_ARGUMENT");
  proto::Envelope wrong_body;
  wrong_body.mutable_sample_request()->set_batch_size(4);
  EXPECT_TRUE(stats.Call(wrong_body).has_error());
  proto::Envelope good;
  proto::EpisodeStats* s = good.mutable_episode_stats();
  s->set_actor_id(3);
  s->set_incarnation(1);
  s->set_episode(0);
  s->set_episode_return(12.5);
  s->set_length(40);
  s->set_epsilon(0.5);
  s->set_mean_q(1.25);
  reply = stats.Call(good);
  ASSERT_TRUE(reply.has_control_ack()) << reply.DebugString();
  EXPECT_EQ(reply.control_ack().message(), "counted");
  reply = stats.Call(good);
  EXPECT_EQ(reply.control_ack().message(), "duplicate");
  for (auto command : {proto::Control::SHUTDOWN, proto::Control::CHECKPOINT}) {
    proto::Envelope control;
    control.mutable_control()->set_command(command);
    control.mutable_control()->set_token("anything");
    reply = stats.Call(control);
    ASSERT_TRUE(reply.has_error()) << reply.DebugString();
    EXPECT_EQ(reply.error().code(), "PERMISSION_DENIED");
  }
  // Still serving and stepping: the episode is in episodes.csv at the stop.
  c.learner->Signal(SIGTERM);
  ASSERT_EQ(c.learner->Wait(10), 0);
  std::ifstream episodes(dir + "/episodes.csv");
  std::stringstream text;
  text << episodes.rdbuf();
  EXPECT_NE(text.str().find("\n1,3,0,12.5,40,0,0.5,1.25,,,"), std::string::npos)
      << text.str();
  auto header = nn::ReadLearnerCheckpointHeader(dir + "/learner.ckpt");
  ASSERT_TRUE(header.ok()) << header.status();
  EXPECT_EQ(header->episodes(), 1u);
}

// learner.checkpoint_period_steps: with the time period off, a learner
// killed with SIGKILL after broadcasting step >= 250 has left the
// checkpoint of step 200 (written before step 201 is computed) or later,
// always at a multiple of 100.
TEST(LearnerProcessTest, CheckpointsEveryNStepsSurviveAKill) {
  const std::string dir = FreshDir("steps");
  const std::string config = WriteConfig(dir);
  transport::Context context;
  auto replay = std::make_unique<Subprocess>(std::vector<std::string>{
      XGDRL_REPLAY_BIN, "--config", config, "--endpoint", "tcp://127.0.0.1:*"});
  auto line = replay->ReadLineWith("listening on", milliseconds(10000));
  ASSERT_TRUE(line.has_value());
  const std::string replay_ep = TokenAfter(*line, "listening on ");
  FeedReplay(&context, replay_ep, 4);
  auto learner = std::make_unique<Subprocess>(std::vector<std::string>{
      XGDRL_LEARNER_BIN, "--config", config, "--replay", replay_ep, "--run-dir",
      dir, "--progress-period", "1000", "--set",
      "learner.checkpoint_period_s=0", "learner.checkpoint_period_steps=100"});
  line = learner->ReadLineWith("weights on", milliseconds(10000));
  ASSERT_TRUE(line.has_value());
  transport::Socket sub = Subscribe(&context, TokenAfter(*line, "weights on "));
  std::vector<uint64_t> versions;
  ASSERT_TRUE(ReceiveWeightsUntil(
      &sub, milliseconds(60000), &versions,
      [](const proto::WeightsUpdate& w) { return w.learner_step() >= 250; }));
  learner->Signal(SIGKILL);
  EXPECT_EQ(learner->Wait(10), 128 + SIGKILL);
  auto header = nn::ReadLearnerCheckpointHeader(dir + "/learner.ckpt");
  ASSERT_TRUE(header.ok()) << header.status();
  EXPECT_GE(header->learner_step(), 200u);
  EXPECT_EQ(header->learner_step() % 100, 0u) << header->learner_step();
}

// With learner.learning_rate_final, the rate falls linearly over the
// wall-time budget (as the progress lines show), and the budget ends the run.
TEST(LearnerProcessTest, TheLearningRateAnnealsOverTheBudget) {
  const std::string dir = FreshDir("anneal");
  const std::string config = WriteConfig(dir);
  transport::Context context;
  Subprocess replay(std::vector<std::string>{
      XGDRL_REPLAY_BIN, "--config", config, "--endpoint", "tcp://127.0.0.1:*"});
  auto line = replay.ReadLineWith("listening on", milliseconds(10000));
  ASSERT_TRUE(line.has_value());
  const std::string replay_ep = TokenAfter(*line, "listening on ");
  FeedReplay(&context, replay_ep, 4);
  Subprocess learner(std::vector<std::string>{
      XGDRL_LEARNER_BIN, "--config", config, "--replay", replay_ep, "--run-dir",
      dir, "--progress-period", "0.5", "--set", "learner.max_wall_time_s=4",
      "learner.learning_rate_final=0.0003"});
  std::vector<double> rates;
  const std::string key = "learning rate ";
  while (auto progress = learner.ReadLineWith(key, milliseconds(30000))) {
    rates.push_back(
        std::stod(progress->substr(progress->find(key) + key.size())));
  }
  EXPECT_EQ(learner.Wait(30), 0);
  ASSERT_GE(rates.size(), 3u);
  for (size_t i = 0; i < rates.size(); ++i) {
    EXPECT_LE(rates[i], 0.003);
    EXPECT_GE(rates[i], 0.0003);
    // A line printed while waiting for the replay repeats the last update's
    // rate, so consecutive lines never rise but may be equal.
    if (i > 0) {
      EXPECT_LE(rates[i], rates[i - 1]) << i;
    }
  }
  EXPECT_LT(rates.back(), rates.front());
  // Lines every half second of a 4-second budget: the first in its first
  // half, the last in its second.
  EXPECT_GT(rates.front(), 0.00165);
  EXPECT_LT(rates.back(), 0.00165);
}

// One training run to step 600 that the tests below read: its broadcasts
// and the checkpoint written at its SIGTERM.
class TrainedLearnerTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new std::string(FreshDir("trained"));
    config_ = new std::string(WriteConfig(*dir_));
    context_ = new transport::Context;
    cluster_ = new Cluster(StartCluster(context_, *dir_, *config_));
    sub_ = new transport::Socket(Subscribe(context_, cluster_->weights_ep));
    versions_ = new std::vector<uint64_t>;
    auto trained = ReceiveWeightsUntil(
        sub_, milliseconds(60000 * kTimeScale), versions_,
        [](const proto::WeightsUpdate& w) { return w.learner_step() >= 600; });
    trained_ = trained ? new proto::WeightsUpdate(*trained) : nullptr;
    cluster_->learner->Signal(SIGTERM);
    stop_code_ = cluster_->learner->Wait(10);
  }
  static void TearDownTestSuite() {
    delete trained_;
    delete versions_;
    delete sub_;
    delete cluster_;  // stops the replay
    delete context_;
    delete config_;
    delete dir_;
  }
  void SetUp() override {
    ASSERT_NE(trained_, nullptr) << "no broadcast reached step 600";
    ASSERT_EQ(stop_code_, 0) << "the learner did not stop cleanly";
  }
  // The checkpoint at exit, loaded into a fresh core.
  static std::unique_ptr<UpdateCore> LoadTrained(
      proto::LearnerCheckpointHeader* header) {
    auto core_config = CoreConfigFromRunConfig(testing::TestConfig());
    XG_CHECK(core_config.ok());
    auto core = UpdateCore::Create(*core_config, nullptr);
    XG_CHECK(core.ok());
    auto h = LoadLearnerCheckpoint(*dir_ + "/learner.ckpt", core->get());
    XG_CHECK(h.ok()) << h.status();
    *header = *h;
    return std::move(core).value();
  }

  static std::string* dir_;
  static std::string* config_;
  static transport::Context* context_;
  static Cluster* cluster_;
  static transport::Socket* sub_;
  static std::vector<uint64_t>* versions_;
  static proto::WeightsUpdate* trained_;
  static int stop_code_;
};
std::string* TrainedLearnerTest::dir_ = nullptr;
std::string* TrainedLearnerTest::config_ = nullptr;
transport::Context* TrainedLearnerTest::context_ = nullptr;
Cluster* TrainedLearnerTest::cluster_ = nullptr;
transport::Socket* TrainedLearnerTest::sub_ = nullptr;
std::vector<uint64_t>* TrainedLearnerTest::versions_ = nullptr;
proto::WeightsUpdate* TrainedLearnerTest::trained_ = nullptr;
int TrainedLearnerTest::stop_code_ = -1;

// Broadcast versions only increase, and carry the P network.
TEST_F(TrainedLearnerTest, PublishesIncreasingVersionsWithBothNetworks) {
  ASSERT_GE(versions_->size(), 2u);
  for (size_t i = 1; i < versions_->size(); ++i) {
    EXPECT_GT((*versions_)[i], (*versions_)[i - 1]);
  }
  EXPECT_FALSE(trained_->p_network().empty());
}

// The checkpoint at exit holds Q and P close to the analytic values.
TEST_F(TrainedLearnerTest, LearnsTheAnalyticValues) {
  proto::LearnerCheckpointHeader header;
  auto core = LoadTrained(&header);
  EXPECT_GE(header.learner_step(), 600u);
  EXPECT_GE(header.weights_version(), versions_->back());
  for (int s = 0; s < kStates; ++s) {
    const auto x = StateStack(s);
    const auto q = core->q().Forward(x.data(), 1);
    const auto p = core->p().Forward(x.data(), 1);
    for (int a = 0; a < 2; ++a) {
      EXPECT_NEAR(q(a, 0), AnalyticQ(s, a), 0.15)
          << "Q(s" << s << ", a" << a << ")";
    }
    // Success probability: only action 1 at s2 fails.
    EXPECT_NEAR(p(0, 0), 1.0, 0.15) << "P(s" << s << ", a0)";
    EXPECT_NEAR(p(1, 0), s == kStates - 1 ? 0.0 : 1.0, 0.15)
        << "P(s" << s << ", a1)";
  }
}

// The checkpoint records the run's configuration with the flags applied
// (--replay here), also as read by the header-only reader.
TEST_F(TrainedLearnerTest, TheCheckpointRecordsTheRunConfiguration) {
  proto::LearnerCheckpointHeader header;
  LoadTrained(&header);
  ASSERT_TRUE(header.has_run_config());
  EXPECT_EQ(header.run_config().learner().gamma(),
            testing::TestConfig().learner().gamma());
  EXPECT_EQ(header.run_config().endpoints().replay(), cluster_->replay_ep);
  auto header_only = nn::ReadLearnerCheckpointHeader(*dir_ + "/learner.ckpt");
  ASSERT_TRUE(header_only.ok()) << header_only.status();
  EXPECT_EQ(header_only->learner_step(), header.learner_step());
  EXPECT_EQ(header_only->run_config().SerializeAsString(),
            header.run_config().SerializeAsString());
}

// Resumed while the replay is down, the learner waits and publishes the
// checkpoint's weights as version saved + 1 at the saved step; when the
// replay comes back on the same port (empty, now prioritised) it
// reconnects, finishes its updates, sends priorities, and its losses.csv
// goes on without a gap or a second header. The checkpoint's Q ensemble
// is broadcast until the first update, and is not in the checkpoint after.
// (Last in the suite: it continues the run in the shared directory.)
TEST_F(TrainedLearnerTest, ResumesWhileTheReplayIsDownAndReconnects) {
  proto::LearnerCheckpointHeader header;
  auto core = LoadTrained(&header);
  const uint64_t saved_step = header.learner_step();
  // The checkpoint gets a Q ensemble of one member (the target network):
  // broadcast until the first update, then dropped from broadcasts and
  // checkpoints.
  const std::string ckpt = *dir_ + "/learner.ckpt";
  const proto::NnWeights member =
      nn::WeightsToProto(core->q_target(), nn::TensorEncoding::kRawBytes);
  {
    auto file = nn::ReadLearnerCheckpointFile(ckpt);
    ASSERT_TRUE(file.ok()) << file.status();
    file->q_ensemble = {member};
    ASSERT_TRUE(nn::WriteLearnerCheckpointFile(ckpt, *std::move(file)).ok());
  }
  cluster_->replay->Signal(SIGTERM);
  ASSERT_EQ(cluster_->replay->Wait(10), 0);
  cluster_->replay.reset();
  const std::string& replay_ep = cluster_->replay_ep;
  auto learner = std::make_unique<Subprocess>(std::vector<std::string>{
      XGDRL_LEARNER_BIN, "--config", *config_, "--replay", replay_ep,
      "--run-dir", *dir_, "--resume", "--weights", cluster_->weights_ep,
      "--stats", "tcp://127.0.0.1:*", "--set",
      "learner.max_updates=" + std::to_string(saved_step + 30),
      "replay.sampler=PRIORITIZED"});
  auto line = learner->ReadLineWith("weights on", milliseconds(10000));
  ASSERT_TRUE(line.has_value());
  EXPECT_NE(line->find("step " + std::to_string(saved_step)),
            std::string::npos);
  std::vector<uint64_t> versions;
  auto resumed = ReceiveWeightsUntil(
      sub_, milliseconds(10000), &versions, [&](const proto::WeightsUpdate& w) {
        return w.version() == header.weights_version() + 1;
      });
  ASSERT_TRUE(resumed.has_value());
  EXPECT_EQ(resumed->learner_step(), saved_step);
  proto::NnWeights q_weights;
  ASSERT_TRUE(q_weights.ParseFromString(resumed->network()));
  auto q_net = nn::NetworkFromProto(q_weights);
  ASSERT_TRUE(q_net.ok()) << q_net.status();
  EXPECT_EQ(Params(**q_net), Params(core->q()));  // bitwise
  ASSERT_EQ(resumed->q_ensemble_size(), 1);
  proto::NnWeights member_weights;
  ASSERT_TRUE(member_weights.ParseFromString(resumed->q_ensemble(0)));
  auto member_net = nn::NetworkFromProto(member_weights);
  ASSERT_TRUE(member_net.ok()) << member_net.status();
  EXPECT_EQ(Params(**member_net), Params(core->q_target()));

  auto replay = std::make_unique<Subprocess>(std::vector<std::string>{
      XGDRL_REPLAY_BIN, "--config", *config_, "--endpoint", replay_ep, "--set",
      "replay.sampler=PRIORITIZED"});
  ASSERT_TRUE(replay->ReadLineWith("listening on", milliseconds(10000)));
  FeedReplay(context_, replay_ep, 4);
  ASSERT_EQ(learner->Wait(30), 0);
  {
    Client control(context_, transport::SocketKind::kDealer, replay_ep);
    proto::Envelope request;
    request.mutable_control()->set_command(proto::Control::STATS);
    const proto::Envelope reply = control.Call(request);
    ASSERT_TRUE(reply.has_replay_stats()) << reply.DebugString();
    EXPECT_GE(reply.replay_stats().priority_updates(), 1u);
    EXPECT_GE(reply.replay_stats().samples(), 30u * 64);  // Q + P batches
  }
  replay->Signal(SIGTERM);
  EXPECT_EQ(replay->Wait(10), 0);

  proto::LearnerCheckpointHeader after;
  LoadTrained(&after);
  EXPECT_EQ(after.learner_step(), saved_step + 30);
  EXPECT_EQ(after.q_ensemble_members(), 0u);
  int headers = 0;
  const std::vector<uint64_t> steps =
      LossSteps(*dir_ + "/losses.csv", &headers);
  EXPECT_EQ(headers, 1);
  ASSERT_EQ(steps.size(), saved_step + 30);
  for (size_t i = 0; i < steps.size(); ++i) ASSERT_EQ(steps[i], i + 1);
}

}  // namespace
}  // namespace xgdrl::learner
