// The learner's stats endpoint against forged reports (issue "Reliability"
// finding 4): a real ROUTER on loopback, driven one message at a time.
#include "learner/stats_server.h"

#include <gtest/gtest.h>

#include <limits>
#include <sstream>
#include <vector>

#include "transport/envelope.h"

namespace xgdrl::learner {
namespace {

using std::chrono::milliseconds;

class StatsServerTest : public ::testing::Test {
 protected:
  void SetUp() override {
    StatsServer::Handlers handlers;
    handlers.on_episode = [this](const proto::EpisodeStats& s) {
      counted_.push_back(s.episode());
    };
    auto server =
        StatsServer::Create(&context_, "tcp://127.0.0.1:*", handlers, &log_);
    ASSERT_TRUE(server.ok()) << server.status();
    server_ = std::move(server).value();
    auto client =
        transport::Socket::Create(&context_, transport::SocketKind::kDealer);
    ASSERT_TRUE(client.ok());
    client_ = std::make_unique<transport::Socket>(std::move(client).value());
    ASSERT_TRUE(client_->Connect(server_->endpoint()).ok());
  }

  // One request, served, and its reply.
  proto::Envelope Call(const proto::Envelope& request) {
    XG_CHECK(transport::SendEnvelope(client_.get(), request).ok());
    zmq::pollitem_t item{server_->socket()->raw().handle(), 0, ZMQ_POLLIN, 0};
    XG_CHECK(zmq::poll(&item, 1, milliseconds(5000)) == 1) << "no request";
    server_->HandleReadable();
    auto reply =
        transport::ReceiveEnvelope(client_.get(), milliseconds(5000), 1 << 16);
    XG_CHECK(reply.ok()) << reply.status();
    return *reply;
  }

  proto::Envelope Episode(uint32_t actor, uint64_t incarnation,
                          uint32_t episode) {
    proto::Envelope e;
    proto::EpisodeStats* s = e.mutable_episode_stats();
    s->set_actor_id(actor);
    s->set_incarnation(incarnation);
    s->set_episode(episode);
    s->set_episode_return(450.5);
    s->set_length(300);
    s->set_frames(900);
    s->set_epsilon(0.1);
    return e;
  }

  transport::Context context_;
  std::ostringstream log_;
  std::unique_ptr<StatsServer> server_;
  std::unique_ptr<transport::Socket> client_;
  std::vector<uint64_t> counted_;
};

TEST_F(StatsServerTest,
       AForgedEpisodeNumberDoesNotBlockTheStreamsNextEpisodes) {
  EXPECT_EQ(Call(Episode(1, 1, 0)).control_ack().message(), "counted");
  const proto::Envelope forged =
      Call(Episode(1, 1, std::numeric_limits<uint32_t>::max()));
  ASSERT_TRUE(forged.has_error()) << forged.DebugString();
  EXPECT_EQ(forged.error().code(), "OUT_OF_RANGE");
  EXPECT_EQ(Call(Episode(1, 1, 1)).control_ack().message(), "counted");
  EXPECT_EQ(Call(Episode(1, 1, 1)).control_ack().message(), "duplicate");
  // A small gap (a report lost for good) is still counted.
  EXPECT_EQ(Call(Episode(1, 1, 5)).control_ack().message(), "counted");
  EXPECT_EQ(counted_, (std::vector<uint64_t>{0, 1, 5}));
}

TEST_F(StatsServerTest, ImplausibleReportsAreRefusedAndNotCounted) {
  proto::Envelope huge_return = Episode(2, 1, 0);
  huge_return.mutable_episode_stats()->set_episode_return(1e308);
  proto::Envelope huge_frames = Episode(2, 1, 0);
  huge_frames.mutable_episode_stats()->set_frames(uint64_t{1} << 40);
  proto::Envelope huge_length = Episode(2, 1, 0);
  huge_length.mutable_episode_stats()->set_length(4000000000u);
  for (const proto::Envelope& e : {huge_return, huge_frames, huge_length}) {
    const proto::Envelope reply = Call(e);
    ASSERT_TRUE(reply.has_error()) << reply.DebugString();
    EXPECT_EQ(reply.error().code(), "INVALID_ARGUMENT");
  }
  EXPECT_TRUE(counted_.empty());
  EXPECT_EQ(Call(Episode(2, 1, 0)).control_ack().message(), "counted");
}

TEST_F(StatsServerTest, AFloodOfStreamsIsBoundedAndForgetsTheOldestFirst) {
  EXPECT_EQ(Call(Episode(1, 1, 0)).control_ack().message(), "counted");
  for (uint32_t i = 0; i < StatsServer::kMaxStreams - 1; ++i) {
    ASSERT_EQ(Call(Episode(1000 + i, 7, 0)).control_ack().message(), "counted");
  }
  // The real stream is now the least recently seen: refresh it, then
  // overflow the table.
  EXPECT_EQ(Call(Episode(1, 1, 1)).control_ack().message(), "counted");
  for (uint32_t i = 0; i < 100; ++i) {
    ASSERT_EQ(Call(Episode(90000 + i, 7, 0)).control_ack().message(),
              "counted");
  }
  // Still tracked (the oldest fakes went first): a resend is a duplicate.
  EXPECT_EQ(Call(Episode(1, 1, 1)).control_ack().message(), "duplicate");
  // The first fakes were forgotten: their resends count as new streams.
  EXPECT_EQ(Call(Episode(1000, 7, 0)).control_ack().message(), "counted");
}

}  // namespace
}  // namespace xgdrl::learner
