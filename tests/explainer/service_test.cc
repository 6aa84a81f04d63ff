// The explainer service end to end over loopback TCP, in process.
#include <gtest/gtest.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <set>
#include <thread>

#include "explainer/client.h"
#include "monitoring/actor_state_publisher.h"
#include "monitoring/explain_wire.h"
#include "monitoring/resource_reporter.h"
#include "nn/net_config.h"
#include "nn/network.h"
#include "tests/explainer/test_util.h"
#include "transport/envelope.h"

namespace xgdrl::explainer {
namespace {

using std::chrono::milliseconds;
using testing::MakeFrames;
using testing::MakeWeights;
using testing::RunningService;
using testing::TestConfig;

constexpr milliseconds kTimeout(5000);

// A learner stand-in: a PUB the explainer subscribes to.
class FakeLearner {
 public:
  explicit FakeLearner(transport::Context* context) {
    auto socket =
        transport::Socket::Create(context, transport::SocketKind::kPub);
    XG_CHECK(socket.ok());
    socket_.emplace(std::move(socket).value());
    XG_CHECK(socket_->Bind("tcp://127.0.0.1:*").ok());
    endpoint_ = *socket_->LastEndpoint();
  }
  const std::string& endpoint() const { return endpoint_; }
  // Publishes `update` until the explainer reports its version (PUB drops
  // messages for subscribers that are not connected yet).
  void PublishUntilInstalled(const proto::WeightsUpdate& update,
                             ExplainClient* client) {
    proto::Envelope envelope;
    *envelope.mutable_weights() = update;
    const std::string payload = transport::EncodeEnvelope(envelope);
    const auto deadline = std::chrono::steady_clock::now() + kTimeout;
    while (std::chrono::steady_clock::now() < deadline) {
      ASSERT_TRUE(socket_->Send(payload).ok());
      auto status = client->GetStatus(kTimeout);
      ASSERT_TRUE(status.ok()) << status.status();
      if (status->weights_version() == update.version()) return;
    }
    FAIL() << "weights v" << update.version() << " never installed";
  }

 private:
  std::optional<transport::Socket> socket_;
  std::string endpoint_;
};

proto::ExplainRequest WhyFrames(int seed) {
  proto::ExplainRequest r;
  *r.mutable_state()->mutable_frames() = MakeFrames(seed);
  r.set_question(proto::WHY);
  return r;
}

TEST(ExplainerServiceTest, AnswersWithAdvancingWeightsVersion) {
  transport::Context context;
  FakeLearner learner(&context);
  RunningService service(TestConfig(), learner.endpoint());
  auto client = ExplainClient::Connect(&context, service.endpoint());
  ASSERT_TRUE(client.ok());

  // No weights yet: a clear error, not a hang or a crash.
  auto early = (*client)->Explain(WhyFrames(1), kTimeout);
  EXPECT_EQ(early.status().code(), StatusCode::kFailedPrecondition);
  EXPECT_NE(early.status().message().find("no weights"), std::string::npos);

  learner.PublishUntilInstalled(MakeWeights(1, 11), client->get());
  auto first = (*client)->Explain(WhyFrames(1), kTimeout);
  ASSERT_TRUE(first.ok()) << first.status();
  EXPECT_EQ(first->weights_version(), 1u);
  ASSERT_EQ(first->actions_size(), 12);
  EXPECT_TRUE(first->p_learning_available());
  for (const proto::ActionExplanation& a : first->actions()) {
    EXPECT_GE(a.p_learning(), 0.0f);
    EXPECT_LE(a.p_learning(), 1.0f);
    EXPECT_GE(a.p_introspection_rectified(), 0.0);
    EXPECT_LE(a.p_introspection_rectified(), 1.0);
    EXPECT_GE(a.p_introspection_normalized(), 0.0);
    EXPECT_LE(a.p_introspection_normalized(), 1.0);
  }
  // greedy = argmax Q.
  int best = 0;
  for (int i = 1; i < 12; ++i) {
    if (first->actions(i).q() > first->actions(best).q()) best = i;
  }
  EXPECT_EQ(first->greedy_action(), static_cast<uint32_t>(best));
  EXPECT_DOUBLE_EQ(first->goal_reward(), 50.0);  // the frames' running return

  learner.PublishUntilInstalled(MakeWeights(2, 22), client->get());
  proto::ExplainRequest why_not = WhyFrames(1);
  why_not.set_question(proto::WHY_NOT);
  why_not.set_action((first->greedy_action() + 1) % 12);
  auto second = (*client)->Explain(why_not, kTimeout);
  ASSERT_TRUE(second.ok()) << second.status();
  EXPECT_EQ(second->weights_version(), 2u);
  EXPECT_NE(second->text().find("Why not action"), std::string::npos);
  // Different weights, different values.
  EXPECT_NE(second->actions(0).q(), first->actions(0).q());
}

TEST(ExplainerServiceTest, PLearningIsThePNetworksOutputEvenForExtremeStates) {
  transport::Context context;
  FakeLearner pub(&context);
  RunningService with_weights(TestConfig(), pub.endpoint());
  auto c2 = ExplainClient::Connect(&context, with_weights.endpoint());
  ASSERT_TRUE(c2.ok());
  pub.PublishUntilInstalled(MakeWeights(1, 5), c2->get());
  for (uint8_t value : {uint8_t{0}, uint8_t{255}, uint8_t{128}}) {
    proto::ExplainRequest r;
    proto::FrameSet* set = r.mutable_state()->mutable_frames();
    for (int f = 0; f < 3; ++f) {
      proto::Frame* frame = set->add_frames();
      frame->set_height(96);
      frame->set_width(96);
      frame->set_encoding(proto::FRAME_RAW_GRAY8);
      frame->set_data(std::string(96 * 96, static_cast<char>(value)));
    }
    set->set_running_return(10);
    r.set_question(proto::WHY);
    auto e = (*c2)->Explain(r, kTimeout);
    ASSERT_TRUE(e.ok()) << e.status();
    // The served P is the P-network's own output on the state, computed
    // here without the service (MakeWeights draws P from seed + 1000).
    auto p_net = nn::Network::Create(nn::PaperPConfig(), 5 + 1000);
    ASSERT_TRUE(p_net.ok());
    const std::vector<float> input(3 * 96 * 96, value / 255.0f);
    const auto expected = (*p_net)->Forward(input.data(), 1);
    ASSERT_EQ(e->actions_size(), 12);
    for (int i = 0; i < 12; ++i) {
      const auto& a = e->actions(i);
      EXPECT_FLOAT_EQ(a.p_learning(), expected(i, 0)) << int(value) << " " << i;
      EXPECT_GE(a.p_learning(), 0.0f);
      EXPECT_LE(a.p_learning(), 1.0f);
    }
  }
}

TEST(ExplainerServiceTest, LiveActorStateIsExplained) {
  transport::Context context;
  FakeLearner learner(&context);
  RunningService service(TestConfig(), learner.endpoint());
  auto client = ExplainClient::Connect(&context, service.endpoint());
  ASSERT_TRUE(client.ok());
  learner.PublishUntilInstalled(MakeWeights(3, 33), client->get());

  monitoring::ActorStatePublisherOptions options;
  options.endpoint = service.endpoint();
  options.actor_id = 2;
  auto publisher = monitoring::ActorStatePublisher::Create(options);
  ASSERT_TRUE(publisher.ok());
  monitoring::ActorStateData data;
  for (int f = 0; f < 3; ++f) {
    data.frames.push_back(std::vector<uint8_t>(96 * 96, uint8_t(40 * f)));
  }
  data.track_seed = 5;
  data.actions = {4, 4, 1};
  data.env = TestConfig().env();
  data.epsilon = 0.25;
  data.episode = 9;
  data.step = 3;
  data.weights_version = 3;
  data.running_return = 12.5;
  const auto deadline = std::chrono::steady_clock::now() + kTimeout;
  bool known = false;
  while (!known && std::chrono::steady_clock::now() < deadline) {
    (*publisher)->Publish(data);
    auto status = (*client)->GetStatus(kTimeout);
    ASSERT_TRUE(status.ok());
    known = status->actors_size() == 1 && status->actors(0) == 2;
  }
  ASSERT_TRUE(known) << service.log();

  proto::ExplainRequest r;
  r.mutable_state()->set_actor_id(2);
  r.set_question(proto::WHY_NOT);
  r.set_action(5);
  r.set_include_frames(true);
  auto e = (*client)->Explain(r, kTimeout);
  ASSERT_TRUE(e.ok()) << e.status();
  EXPECT_EQ(e->asked_action(), 5u);
  EXPECT_EQ(e->state().episode(), 9u);
  EXPECT_DOUBLE_EQ(e->state().epsilon(), 0.25);
  EXPECT_DOUBLE_EQ(e->goal_reward(), 12.5);
  EXPECT_EQ(e->frames_size(), 3);
  EXPECT_NE(e->goal_reward_source().find("actor 2"), std::string::npos);
}

// Finding 7 of the "Reliability" issue: 5,000 fake actor ids added 96 MB.
// The live-actor table keeps the most recently heard kMaxLiveActors.
TEST(ExplainerServiceTest, FakeActorIdsCannotGrowTheLiveActorTable) {
  transport::Context context;
  RunningService service(TestConfig(), "");
  auto client = ExplainClient::Connect(&context, service.endpoint());
  ASSERT_TRUE(client.ok());
  const uint32_t first = 1000;
  const uint32_t count = ExplainerService::kMaxLiveActors + 100;
  // Room for every state in the queue, and time: a slow (sanitized) service
  // must not make a send time out, which is not what this test is about.
  transport::SocketOptions options;
  options.send_hwm = static_cast<int>(count) + 10;
  options.send_timeout_ms = 30000;
  auto dealer = transport::Socket::Create(
      &context, transport::SocketKind::kDealer, options);
  ASSERT_TRUE(dealer.ok());
  ASSERT_TRUE(dealer->Connect(service.endpoint()).ok());
  const proto::FrameSet frames = MakeFrames(4);
  for (uint32_t id = first; id < first + count; ++id) {
    proto::ExplainEnvelope e;
    proto::ActorState* state = e.mutable_actor_state();
    state->set_actor_id(id);
    *state->mutable_frames() = frames.frames();
    state->mutable_snapshot()->set_track_seed(1);
    ASSERT_TRUE(dealer->Send(monitoring::EncodeExplainEnvelope(e)).ok());
  }
  // One-way messages: wait (bounded) until the last one was taken in.
  const auto deadline = std::chrono::steady_clock::now() + kTimeout;
  std::set<uint32_t> ids;
  while (std::chrono::steady_clock::now() < deadline &&
         ids.count(first + count - 1) == 0) {
    auto status = (*client)->GetStatus(kTimeout);
    ASSERT_TRUE(status.ok()) << status.status();
    ids = std::set<uint32_t>(status->actors().begin(), status->actors().end());
  }
  ASSERT_EQ(ids.count(first + count - 1), 1u) << service.log();
  EXPECT_EQ(ids.size(), ExplainerService::kMaxLiveActors);
  EXPECT_EQ(ids.count(first), 0u);  // the least recently heard went first
}

TEST(ExplainerServiceTest, BadRequestsGetErrorsWhileAGoodClientIsServed) {
  transport::Context context;
  FakeLearner learner(&context);
  RunningService service(TestConfig(), learner.endpoint());
  {
    auto client = ExplainClient::Connect(&context, service.endpoint());
    ASSERT_TRUE(client.ok());
    learner.PublishUntilInstalled(MakeWeights(1, 7), client->get());
  }

  std::atomic<bool> done{false};
  std::atomic<int> good{0}, bad{0};
  std::thread good_client([&] {
    auto client = ExplainClient::Connect(&context, service.endpoint());
    XG_CHECK(client.ok());
    while (!done.load() || good.load() < 20) {
      auto e = (*client)->Explain(WhyFrames(good.load()), kTimeout);
      (e.ok() ? good : bad).fetch_add(1);
    }
  });

  // A raw DEALER for bytes no well-behaved client would send.
  auto raw =
      transport::Socket::Create(&context, transport::SocketKind::kDealer);
  ASSERT_TRUE(raw.ok());
  ASSERT_TRUE(raw->Connect(service.endpoint()).ok());
  auto expect_error = [&](const std::string& bytes, StatusCode code,
                          const char* what) {
    ASSERT_TRUE(raw->Send(bytes).ok());
    auto frames = raw->Receive(kTimeout);
    ASSERT_TRUE(frames.ok()) << what << ": " << frames.status();
    auto reply = monitoring::DecodeExplainEnvelope(
        (*frames)[0].data(), (*frames)[0].size(), 1 << 20);
    ASSERT_TRUE(reply.ok()) << what;
    ASSERT_TRUE(reply->has_error()) << what;
    EXPECT_EQ(reply->error().code(), StatusCodeName(code)) << what;
  };
  auto request = [](const proto::ExplainRequest& r) {
    proto::ExplainEnvelope e;
    *e.mutable_explain_request() = r;
    return monitoring::EncodeExplainEnvelope(e);
  };
  expect_error("\xff\xff\xff garbage", StatusCode::kInvalidArgument,
               "malformed");
  {
    proto::ExplainEnvelope e;
    e.mutable_status_request();
    e.set_protocol_version(99);
    expect_error(e.SerializeAsString(), StatusCode::kInvalidArgument,
                 "version");
  }
  expect_error(monitoring::EncodeExplainEnvelope({}),
               StatusCode::kInvalidArgument, "no body");
  {
    // Bigger than max_request_bytes (64 KiB) yet under the socket cap.
    proto::ExplainRequest r = WhyFrames(1);
    r.mutable_state()->mutable_frames()->mutable_frames(0)->set_data(
        std::string(200 * 1024, 'x'));
    expect_error(request(r), StatusCode::kInvalidArgument, "oversized");
  }
  {
    proto::ExplainRequest r;
    r.mutable_state()->set_actor_id(42);
    r.set_question(proto::WHY);
    expect_error(request(r), StatusCode::kNotFound, "unknown actor");
  }
  {
    proto::ExplainRequest r = WhyFrames(1);
    r.set_action(99);
    expect_error(request(r), StatusCode::kInvalidArgument, "unknown action");
  }
  {
    proto::ExplainRequest r = WhyFrames(1);
    r.set_question(proto::WHY_NOT);
    expect_error(request(r), StatusCode::kInvalidArgument, "why-not, no B");
  }
  {
    proto::ExplainRequest r = WhyFrames(1);
    r.mutable_state()->mutable_frames()->mutable_frames()->RemoveLast();
    expect_error(request(r), StatusCode::kInvalidArgument, "two frames");
  }
  {
    proto::ExplainRequest r = WhyFrames(1);
    proto::Frame* f = r.mutable_state()->mutable_frames()->mutable_frames(1);
    f->set_encoding(proto::FRAME_RAW_GRAY8);
    f->set_data(std::string(10, 'x'));
    expect_error(request(r), StatusCode::kInvalidArgument, "bad shape");
  }
  {
    proto::ExplainRequest r = WhyFrames(1);
    r.mutable_state()->mutable_frames()->clear_running_return();
    expect_error(request(r), StatusCode::kInvalidArgument, "no R_T");
  }
  {
    proto::ExplainEnvelope e;
    e.mutable_explanation();  // a reply body sent as a request
    expect_error(monitoring::EncodeExplainEnvelope(e),
                 StatusCode::kInvalidArgument, "reply body");
  }
  {
    proto::ExplainEnvelope e;
    e.mutable_ground_truth_request()->mutable_state()->set_actor_id(42);
    e.mutable_ground_truth_request()->set_rollouts_per_action(4);
    expect_error(monitoring::EncodeExplainEnvelope(e), StatusCode::kNotFound,
                 "ground truth, unknown actor");
  }
  {
    proto::ExplainEnvelope e;
    proto::EpisodeSnapshot* s =
        e.mutable_ground_truth_request()->mutable_state()->mutable_snapshot();
    s->set_track_seed(1);
    *s->mutable_env() = TestConfig().env();
    e.mutable_ground_truth_request()->set_rollouts_per_action(100000);
    expect_error(monitoring::EncodeExplainEnvelope(e), StatusCode::kOutOfRange,
                 "too many rollouts");
  }
  {
    // A two-frame message.
    std::vector<zmq::message_t> frames;
    frames.emplace_back(std::string("a"));
    frames.emplace_back(std::string("b"));
    ASSERT_TRUE(raw->Send(std::move(frames)).ok());
    auto reply = raw->Receive(kTimeout);
    ASSERT_TRUE(reply.ok());
    auto decoded = monitoring::DecodeExplainEnvelope(
        (*reply)[0].data(), (*reply)[0].size(), 1 << 20);
    ASSERT_TRUE(decoded.ok());
    EXPECT_TRUE(decoded->has_error());
  }
  done = true;
  good_client.join();
  EXPECT_EQ(bad.load(), 0);
  EXPECT_GE(good.load(), 20);
  // Still serving afterwards.
  auto client = ExplainClient::Connect(&context, service.endpoint());
  ASSERT_TRUE(client.ok());
  EXPECT_TRUE((*client)->Explain(WhyFrames(3), kTimeout).ok());
}

TEST(ExplainerServiceTest, ResourceLedgerHasARowPerProcess) {
  const std::string dir =
      (std::filesystem::temp_directory_path() /
       ("xgdrl_explainer_ledger_" + std::to_string(getpid())))
          .string();
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  transport::Context context;
  {
    RunningService service(TestConfig(), "", dir);
    // Stand-ins for the cluster's processes (same pid here; the binary test
    // covers a separate process).
    const std::vector<std::pair<std::string, uint32_t>> roles = {
        {"replay", 0},
        {"learner", 0},
        {"actor", 0},
        {"actor", 1},
        {"explainer", 0}};
    std::vector<std::unique_ptr<monitoring::ResourceReporter>> reporters;
    for (const auto& [role, index] : roles) {
      monitoring::ResourceReporterOptions o;
      o.endpoint = service.endpoint();
      o.role = role;
      o.role_index = index;
      auto r = monitoring::ResourceReporter::Create(o);
      ASSERT_TRUE(r.ok());
      reporters.push_back(std::move(r).value());
    }
    auto client = ExplainClient::Connect(&context, service.endpoint());
    ASSERT_TRUE(client.ok());
    const auto deadline = std::chrono::steady_clock::now() + kTimeout;
    proto::ResourcesReply reply;
    while (std::chrono::steady_clock::now() < deadline) {
      for (auto& r : reporters) ASSERT_TRUE(r->ReportNow().ok());
      proto::ResourcesRequest request;
      request.set_history(true);
      auto got = (*client)->Resources(request, kTimeout);
      ASSERT_TRUE(got.ok());
      reply = *got;
      if (reply.current_size() == 5 && reply.rows_total() >= 10) break;
    }
    ASSERT_EQ(reply.current_size(), 5);
    EXPECT_GE(reply.history_size(), 10);
    EXPECT_EQ(reply.csv_path(), dir + "/resources.csv");
    std::set<std::string> seen;
    for (const proto::ResourceRow& row : reply.current()) {
      const proto::ResourceReport& r = row.report();
      seen.insert(r.role() + "/" + std::to_string(r.role_index()));
      EXPECT_EQ(r.pid(), static_cast<uint32_t>(getpid()));
      EXPECT_GT(r.rss_bytes(), 1u << 20);
      EXPECT_GE(r.peak_rss_bytes(), r.rss_bytes());
      EXPECT_GE(r.vms_bytes(), r.rss_bytes());
      EXPECT_GE(r.threads(), 2u);
      EXPECT_GE(r.cpu_percent(), 0.0);
      EXPECT_LT(r.cpu_percent(), 100.0 * 1024);
      EXPECT_GT(row.unix_time_s(), 1.6e9);
    }
    EXPECT_EQ(seen.size(), 5u);
  }
  std::ifstream csv(dir + "/resources.csv");
  std::string header;
  std::getline(csv, header);
  EXPECT_EQ(header, ResourceLedger::kCsvHeader);
  std::set<std::string> roles;
  int lines = 0;
  for (std::string line; std::getline(csv, line); ++lines) {
    std::stringstream in(line);
    std::string time, role, index;
    std::getline(in, time, ',');
    std::getline(in, role, ',');
    std::getline(in, index, ',');
    roles.insert(role + "/" + index);
    EXPECT_GT(std::stod(time), 1.6e9);
  }
  EXPECT_GE(lines, 10);
  EXPECT_EQ(roles, (std::set<std::string>{"actor/0", "actor/1", "explainer/0",
                                          "learner/0", "replay/0"}));
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace xgdrl::explainer
