// ReplayClient and WeightsPublisher in one process: a ROUTER in the test
// plays the replay; a WeightsSubscriber plays an actor.
#include "learner/replay_client.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <sstream>
#include <thread>

#include "learner/update_core.h"
#include "learner/weights_publisher.h"
#include "nn/io/proto_convert.h"
#include "tests/learner/test_config.h"
#include "transport/envelope.h"
#include "transport/weights_subscriber.h"

namespace xgdrl::learner {
namespace {

using std::chrono::milliseconds;
using Clock = std::chrono::steady_clock;

// This process's requests carry its pid as the batch size: under a
// parallel ctest another test process may take over a port this one just
// freed, and its requests must not count here.
uint32_t Marker() { return static_cast<uint32_t>(::getpid()); }

// A ROUTER that stands in for the replay: receives this process's requests
// and answers any of them with a PriorityUpdateAck carrying its id.
class FakeReplay {
 public:
  explicit FakeReplay(transport::Context* context,
                      const std::string& endpoint = "tcp://127.0.0.1:*") {
    auto s = transport::Socket::Create(context, transport::SocketKind::kRouter);
    XG_CHECK(s.ok());
    socket_.emplace(std::move(s).value());
    Status bound = socket_->Bind(endpoint);
    for (int i = 0; i < 100 && !bound.ok(); ++i) {  // the port may linger
      std::this_thread::sleep_for(milliseconds(20));
      bound = socket_->Bind(endpoint);
    }
    XG_CHECK(bound.ok()) << bound;
    endpoint_ = *socket_->LastEndpoint();
  }
  const std::string& endpoint() const { return endpoint_; }

  // Receives n requests (at most 5 s); their ids in arrival order.
  std::vector<uint64_t> Receive(int n) {
    std::vector<uint64_t> ids;
    const auto end = Clock::now() + std::chrono::seconds(5);
    while (static_cast<int>(ids.size()) < n && Clock::now() < end) {
      auto m = socket_->ReceiveRouted(milliseconds(20));
      if (!m.ok()) continue;
      identity_ = m->identity;
      auto e = transport::DecodeEnvelope(m->frames[0].data(),
                                         m->frames[0].size(), 1 << 20);
      if (!e.ok() || e->sample_request().batch_size() != Marker()) continue;
      ids.push_back(e->request_id());
    }
    return ids;
  }
  void Answer(uint64_t id) {
    proto::Envelope reply;
    reply.set_request_id(id);
    reply.mutable_priority_update_ack();
    XG_CHECK(socket_->SendTo(identity_, transport::EncodeEnvelope(reply)).ok());
  }

 private:
  std::optional<transport::Socket> socket_;
  std::string endpoint_;
  std::string identity_;
};

proto::Envelope Request() {
  proto::Envelope e;
  e.mutable_sample_request()->set_batch_size(Marker());
  return e;
}

class ReplayClientTest : public ::testing::Test {
 protected:
  std::unique_ptr<ReplayClient> Client(const std::string& endpoint) {
    auto c = ReplayClient::Create(&context_, endpoint, 1 << 20, &log_);
    XG_CHECK(c.ok()) << c.status();
    return std::move(c).value();
  }
  transport::Context context_;
  std::ostringstream log_;
};

// Await returns the reply with its id; a late reply to another request
// is dropped on the way.
TEST_F(ReplayClientTest, AwaitReturnsItsOwnReplyAndDropsOthers) {
  FakeReplay replay(&context_);
  auto client = Client(replay.endpoint());
  uint64_t first = 0, second = 0;
  ASSERT_TRUE(client->Send(Request(), &first).ok());
  ASSERT_TRUE(client->Send(Request(), &second).ok());
  EXPECT_LT(first, second);
  ASSERT_EQ(replay.Receive(2), (std::vector<uint64_t>{first, second}));
  replay.Answer(first);  // late: nobody waits for it any more
  replay.Answer(second);
  auto reply = client->Await(second, milliseconds(5000));
  ASSERT_TRUE(reply.ok()) << reply.status();
  EXPECT_EQ(reply->request_id(), second);
  // The dropped one does not come back.
  EXPECT_EQ(client->Await(first, milliseconds(200)).status().code(),
            StatusCode::kDeadlineExceeded);
}

// While it waits, the idle callback runs again and again, never more often
// than every kIdlePeriod, and should_stop ends the wait; no reply is a
// deadline. Nothing here counts calls per wall-clock interval: a starved
// process (a busy machine) polls less often, which only lengthens the gaps.
TEST_F(ReplayClientTest, WaitingServesTheIdleCallbackAndStops) {
  FakeReplay replay(&context_);
  auto client = Client(replay.endpoint());
  int idle = 0;
  client->set_idle([&] { ++idle; });
  uint64_t id = 0;
  ASSERT_TRUE(client->Send(Request(), &id).ok());
  const auto start = Clock::now();
  EXPECT_EQ(client->Await(id, milliseconds(400)).status().code(),
            StatusCode::kDeadlineExceeded);
  EXPECT_GE(Clock::now() - start, milliseconds(400));
  EXPECT_GE(idle, 1);  // every kIdlePeriod (50 ms) on an idle machine: 8
  // The third call stops the wait: the callback repeats while waiting.
  int calls = 0;
  bool stop = false;
  client->set_should_stop([&] { return stop; });
  client->set_idle([&] { stop = ++calls == 3; });
  const auto second_start = Clock::now();
  EXPECT_EQ(client->Await(id, milliseconds(5000)).status().code(),
            StatusCode::kCancelled);
  EXPECT_EQ(calls, 3);
  // Calls two and three each came at least kIdlePeriod after the one before.
  EXPECT_GE(Clock::now() - second_start, 2 * ReplayClient::kIdlePeriod);
}

// After Reset the client talks to the replay that came back on the same
// port. ZeroMQ drops what the old socket still held (linger 0), but a
// request already handed to the network can still arrive; its late reply
// must not be taken for the new request's.
TEST_F(ReplayClientTest, AfterResetTheNewRequestGetsItsOwnReply) {
  std::string endpoint;
  {  // A port nobody serves: the probe's own context ends with it, so its
     // listener is closed before the client connects (a socket closes
     // asynchronously; a context's end waits for its sockets).
    transport::Context probe_context;
    FakeReplay probe(&probe_context);
    endpoint = probe.endpoint();
  }
  auto client = Client(endpoint);
  uint64_t stale = 0, fresh = 0;
  ASSERT_TRUE(client->Send(Request(), &stale).ok());  // no peer yet
  ASSERT_TRUE(client->Reset().ok());
  FakeReplay replay(&context_, endpoint);
  ASSERT_TRUE(client->Send(Request(), &fresh).ok());
  std::vector<uint64_t> seen;
  for (int i = 0; i < 2 && (seen.empty() || seen.back() != fresh); ++i) {
    for (uint64_t id : replay.Receive(1)) seen.push_back(id);
  }
  ASSERT_FALSE(seen.empty());
  EXPECT_EQ(seen.back(), fresh);
  for (uint64_t id : seen) replay.Answer(id);  // the stale one first, if any
  auto reply = client->Await(fresh, milliseconds(5000));
  ASSERT_TRUE(reply.ok()) << reply.status();
  EXPECT_EQ(reply->request_id(), fresh);
}

// A subscriber that connects after a broadcast gets it from Republish; the
// networks it carries are the core's, bit for bit.
TEST(WeightsPublisherTest, RepublishReachesLateSubscribersWithTheCoresWeights) {
  transport::Context context;
  auto config = CoreConfigFromRunConfig(testing::TestConfig());
  ASSERT_TRUE(config.ok()) << config.status();
  auto core = UpdateCore::Create(*config, nullptr);
  ASSERT_TRUE(core.ok()) << core.status();
  auto publisher = WeightsPublisher::Create(&context, "tcp://127.0.0.1:*");
  ASSERT_TRUE(publisher.ok()) << publisher.status();
  EXPECT_TRUE((*publisher)->Republish().ok());  // nothing yet: a no-op
  ASSERT_TRUE((*publisher)->Publish(3, 40, 1200, core->get()).ok());
  EXPECT_EQ((*publisher)->last_version(), 3u);
  auto subscriber =
      transport::WeightsSubscriber::Connect(&context, (*publisher)->endpoint());
  ASSERT_TRUE(subscriber.ok()) << subscriber.status();
  std::optional<proto::WeightsUpdate> got;
  const auto end = Clock::now() + std::chrono::seconds(10);
  while (!got && Clock::now() < end) {
    ASSERT_TRUE((*publisher)->Republish().ok());
    std::this_thread::sleep_for(milliseconds(20));
    auto polled = subscriber->Poll();
    ASSERT_TRUE(polled.ok()) << polled.status();
    got = *polled;
  }
  ASSERT_TRUE(got.has_value()) << "no broadcast reached the subscriber";
  EXPECT_EQ(got->version(), 3u);
  EXPECT_EQ(got->learner_step(), 40u);
  EXPECT_EQ(got->env_frames(), 1200u);
  proto::NnWeights q;
  ASSERT_TRUE(q.ParseFromString(got->network()));
  auto net = nn::Network::Create((*core)->q().config(), 99);
  ASSERT_TRUE(net.ok());
  ASSERT_TRUE(nn::WeightsFromProto(q, net->get()).ok());
  EXPECT_EQ(
      std::vector<float>((*net)->flat_params().data(),
                         (*net)->flat_params().data() + (*net)->num_params()),
      std::vector<float>(
          (*core)->q().flat_params().data(),
          (*core)->q().flat_params().data() + (*core)->q().num_params()));
}

}  // namespace
}  // namespace xgdrl::learner
