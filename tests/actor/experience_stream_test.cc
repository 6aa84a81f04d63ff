// ExperienceStream against a real in-process replay: every transition is
// stored exactly once, backpressure, resends across replay restarts.
#include "actor/experience_stream.h"

#include <gtest/gtest.h>

#include <chrono>
#include <deque>
#include <memory>
#include <optional>
#include <sstream>
#include <thread>

#include "replay/replay_service.h"
#include "replay/table.h"
#include "tests/actor/replay_thread.h"
#include "transport/envelope.h"

namespace xgdrl::actor {
namespace {

using std::chrono::milliseconds;
using testing::ReplayThread;
using testing::SmokeConfig;

constexpr uint32_t kSize = 16;  // small frames keep the tests fast

proto::RunConfig Config() {
  proto::RunConfig c = SmokeConfig();
  c.mutable_env()->set_frame_size(kSize);
  c.mutable_replay()->set_samples_per_insert(0);  // no rate limit
  c.mutable_replay()->set_min_size_to_sample(1);
  c.mutable_replay()->set_capacity(1000);
  return c;
}

StreamOptions Options() {
  StreamOptions o;
  o.actor_id = 3;
  o.incarnation = 5;
  o.chunk_transitions = 5;
  o.max_unacked_chunks = 3;
  o.ack_timeout = milliseconds(300);
  o.frame_size = kSize;
  o.encoding = proto::FRAME_RAW_GRAY8;
  return o;
}

// Options() for a replay that answers every chunk: an ack late under a
// sanitizer or on a starved machine must not be taken for a lost chunk (its
// resend would count as a duplicate).
StreamOptions PatientOptions() {
  StreamOptions o = Options();
  o.ack_timeout = milliseconds(30000);
  return o;
}

// Plays synthetic episodes into a stream the way the actor does.
class Episodes {
 public:
  explicit Episodes(ExperienceStream* stream) : stream_(stream) {}

  // One agent step; starts an episode first if needed. REQUIRES: room.
  void Step(bool last) {
    if (ids_.empty()) ids_.assign(3, NewFrame());
    proto::Transition t;
    for (uint64_t id : ids_) t.add_obs_frame_ids(id);
    ids_.pop_front();
    ids_.push_back(NewFrame());
    for (uint64_t id : ids_) t.add_next_obs_frame_ids(id);
    t.set_action(step_ % 12);
    t.set_reward(0.5f);
    t.set_terminal(last);
    t.set_episode(episode_);
    t.set_step(step_++);
    ASSERT_TRUE(stream_->AddTransition(t).ok());
    if (last) {
      stream_->Flush();
      ids_.clear();
      ++episode_;
      step_ = 0;
    }
  }

 private:
  uint64_t NewFrame() {
    std::vector<uint8_t> pixels(kSize * kSize, static_cast<uint8_t>(frame_));
    ++frame_;
    auto id = stream_->AddFrame(pixels.data());
    XG_CHECK(id.ok()) << id.status();
    return *id;
  }

  ExperienceStream* stream_;
  std::deque<uint64_t> ids_;
  uint32_t episode_ = 0;
  uint32_t step_ = 0;
  uint32_t frame_ = 0;
};

// Pumps until nothing is held; false on timeout.
bool PumpUntilIdle(ExperienceStream* stream, int max_ms = 20000) {
  const auto end = std::chrono::steady_clock::now() + milliseconds(max_ms);
  while (!stream->idle() && std::chrono::steady_clock::now() < end) {
    if (!stream->Pump(milliseconds(20)).ok()) return false;
  }
  return stream->idle();
}

// Steps n agent steps in episodes of `length`, pumping whenever full.
void Play(Episodes* episodes, ExperienceStream* stream, int n, int length) {
  for (int i = 0; i < n; ++i) {
    while (stream->full()) ASSERT_TRUE(stream->Pump(milliseconds(20)).ok());
    episodes->Step((i + 1) % length == 0);
    ASSERT_TRUE(stream->Pump(milliseconds(0)).ok());
  }
}

class ExperienceStreamTest : public ::testing::Test {
 protected:
  transport::Socket Dealer(const std::string& endpoint) {
    transport::SocketOptions o;
    o.send_timeout_ms = 100;
    auto s =
        transport::Socket::Create(&context_, transport::SocketKind::kDealer, o);
    XG_CHECK(s.ok());
    XG_CHECK(s->Connect(endpoint).ok());
    return std::move(*s);
  }
  // A replay on a free port and a stream to it (replay_, socket_, stream_,
  // episodes_) that has 10 transitions of one episode stored there.
  void StreamTenToAReplay() {
    replay_ = std::make_unique<ReplayThread>(Config(), &context_);
    endpoint_ = replay_->endpoint();
    socket_.emplace(Dealer(endpoint_));
    stream_.emplace(Options(), &*socket_, &log_);
    episodes_.emplace(&*stream_);
    Play(&*episodes_, &*stream_, 10, 100);
    ASSERT_TRUE(PumpUntilIdle(&*stream_));
  }

  transport::Context context_;
  std::ostringstream log_;
  std::unique_ptr<ReplayThread> replay_;
  std::string endpoint_;
  std::optional<transport::Socket> socket_;
  std::optional<ExperienceStream> stream_;
  std::optional<Episodes> episodes_;
};

TEST_F(ExperienceStreamTest, EveryTransitionIsStoredOnceWithItsFrames) {
  ReplayThread replay(Config(), &context_);
  transport::Socket socket = Dealer(replay.endpoint());
  ExperienceStream stream(PatientOptions(), &socket, &log_);
  Episodes episodes(&stream);
  Play(&episodes, &stream, 47, /*length=*/23);  // 2 episodes + 1 step
  stream.Flush();
  ASSERT_TRUE(PumpUntilIdle(&stream));
  replay.Stop();

  const proto::ReplayStats stats = replay.table().Stats();
  EXPECT_EQ(stats.inserts(), 47u);
  ASSERT_EQ(stats.actors_size(), 1);
  EXPECT_EQ(stats.actors(0).actor_id(), 3u);
  EXPECT_EQ(stats.actors(0).incarnation(), 5u);
  EXPECT_EQ(stats.actors(0).transitions(), 47u);
  EXPECT_EQ(stats.actors(0).duplicates(), 0u);
  // Chunks: 5 + 5 + 5 + 5 + 3 per episode, then the single step.
  EXPECT_EQ(stream.counters().chunks_sealed, 11u);
  EXPECT_EQ(stats.actors(0).chunks(), 11u);
  EXPECT_EQ(stream.counters().transitions_acked, 47u);
  // Frames are stored once: 2 episodes of 24 frames, then 2 frames.
  EXPECT_EQ(stats.frames(), 50u);
  EXPECT_EQ(stream.DescribeUnacked(), "none");
}

// A replay stopped by a signal drains (ReplayService::Drain): chunks an
// actor sends after the stop, as under a scheduler's scancel that signals
// every process at once, are stored and acknowledged, not lost.
TEST_F(ExperienceStreamTest, ADrainingReplayStoresChunksSentAfterItsStop) {
  const proto::RunConfig config = Config();
  replay::Table table(replay::TableOptions::FromConfig(config));
  std::ostringstream replay_log;
  auto service = replay::ReplayService::Create(
      config.replay(), "tcp://127.0.0.1:*", &table, &context_, &replay_log);
  ASSERT_TRUE(service.ok()) << service.status();
  std::thread replay([&] {
    // Stopped before the first message; then the drain serves on, until
    // 3 s pass without one.
    XG_CHECK((*service)->Run([] { return true; }).ok());
    XG_CHECK((*service)->Drain(milliseconds(3000), milliseconds(60000)).ok());
  });
  transport::Socket socket = Dealer((*service)->endpoint());
  ExperienceStream stream(Options(), &socket, &log_);
  Episodes episodes(&stream);
  Play(&episodes, &stream, 12, /*length=*/100);
  stream.Flush();
  const bool idle = PumpUntilIdle(&stream);
  replay.join();
  EXPECT_TRUE(idle) << stream.DescribeUnacked();
  EXPECT_EQ(stream.counters().transitions_acked, 12u);
  EXPECT_EQ(table.Stats().inserts(), 12u);
}

TEST_F(ExperienceStreamTest, FullStreamHoldsEverythingUntilTheReplayComes) {
  std::string endpoint;
  {
    ReplayThread probe(Config(), &context_);
    endpoint = probe.endpoint();  // a port nobody serves once stopped
  }
  transport::Socket socket = Dealer(endpoint);
  ExperienceStream stream(Options(), &socket, &log_);
  Episodes episodes(&stream);
  for (int i = 0; i < 15; ++i) {
    ASSERT_FALSE(stream.full());
    episodes.Step(false);
    ASSERT_TRUE(stream.Pump(milliseconds(0)).ok());
  }
  EXPECT_TRUE(stream.full());
  EXPECT_EQ(stream.DescribeUnacked(),
            "3 chunks (sequences 0..2, 15 transitions) and 0 buffered "
            "transitions");
  ReplayThread replay(Config(), &context_, endpoint);
  ASSERT_TRUE(PumpUntilIdle(&stream));
  replay.Stop();
  EXPECT_EQ(replay.table().Stats().inserts(), 15u);
  EXPECT_EQ(stream.counters().transitions_acked, 15u);
}

TEST_F(ExperienceStreamTest, FreshReplayAfterARestartTakesTheStreamOn) {
  StreamTenToAReplay();
  replay_->Stop();
  EXPECT_EQ(replay_->table().Stats().inserts(), 10u);

  // A replay without state on the same port accepts the stream where it is.
  replay_ = std::make_unique<ReplayThread>(Config(), &context_, endpoint_);
  Play(&*episodes_, &*stream_, 12, 100);
  stream_->Flush();
  ASSERT_TRUE(PumpUntilIdle(&*stream_));
  replay_->Stop();
  EXPECT_EQ(replay_->table().Stats().inserts(), 12u);
  EXPECT_EQ(stream_->counters().transitions_acked, 22u);
  EXPECT_EQ(stream_->counters().chunks_lost_by_replay, 0u);
}

// A chunk lost with the old connection to a restarted replay, so that the
// next one arrives first, is resent and stored, not acknowledged by the
// next one's ack (cumulative at the actor). The restarted replay here is a
// relay on the same port that drops the first chunk it receives and hands
// the rest to a fresh table.
TEST_F(ExperienceStreamTest, AChunkLostBeforeAFreshReplayIsResentNotSkipped) {
  StreamTenToAReplay();
  replay_.reset();
  const std::string endpoint = endpoint_;
  ExperienceStream& stream = *stream_;
  Episodes& episodes = *episodes_;

  // Sequences 2, 3 and 4 wait in the socket's queue for a peer (or the
  // first of them still go to the dying connection and are lost there).
  for (int i = 0; i < 15; ++i) {
    episodes.Step(false);
    ASSERT_TRUE(stream.Pump(milliseconds(0)).ok());
  }
  auto router = transport::Socket::Create(
      &context_, transport::SocketKind::kRouter, transport::SocketOptions{});
  ASSERT_TRUE(router.ok());
  Status bound = router->Bind(endpoint);
  for (int i = 0; i < 100 && !bound.ok(); ++i) {  // the port may linger
    std::this_thread::sleep_for(milliseconds(20));
    bound = router->Bind(endpoint);
  }
  ASSERT_TRUE(bound.ok()) << bound;
  replay::Table table(replay::TableOptions::FromConfig(Config()));
  bool dropped = false;
  const auto end = std::chrono::steady_clock::now() + std::chrono::seconds(20);
  while (!stream.idle() && std::chrono::steady_clock::now() < end) {
    ASSERT_TRUE(stream.Pump(milliseconds(0)).ok());
    auto message = router->ReceiveRouted(milliseconds(10));
    if (!message.ok()) continue;  // nothing within 10 ms
    ASSERT_EQ(message->frames.size(), 1u);
    auto request = transport::DecodeEnvelope(
        message->frames[0].data(), message->frames[0].size(), size_t{1} << 24);
    ASSERT_TRUE(request.ok()) << request.status();
    ASSERT_TRUE(request->has_transition_chunk());
    if (!dropped) {  // usually sequence 2; later if 2 died with the old link
      dropped = true;
      continue;
    }
    auto ack = table.InsertChunk(request->transition_chunk());
    ASSERT_TRUE(ack.ok()) << ack.status();
    proto::Envelope reply;
    reply.set_request_id(request->request_id());
    *reply.mutable_chunk_ack() = *ack;
    ASSERT_TRUE(router
                    ->SendTo(message->identity,
                             transport::EncodeEnvelope(std::move(reply)))
                    .ok());
  }
  EXPECT_TRUE(stream.idle()) << stream.DescribeUnacked();
  EXPECT_EQ(table.size(), 15u);
  EXPECT_EQ(stream.counters().transitions_acked, 25u);
}

TEST_F(ExperienceStreamTest, RestoredOlderCheckpointIsRenumberedAndCounted) {
  const std::string checkpoint =
      ::testing::TempDir() + "/actor_stream_test.ckpt";
  auto replay = std::make_unique<ReplayThread>(Config(), &context_);
  const std::string endpoint = replay->endpoint();
  transport::Socket socket = Dealer(endpoint);
  ExperienceStream stream(Options(), &socket, &log_);
  Episodes episodes(&stream);
  Play(&episodes, &stream, 10, 100);  // chunks 0, 1
  ASSERT_TRUE(PumpUntilIdle(&stream));
  replay->Stop();
  ASSERT_TRUE(replay->table().SaveCheckpoint(checkpoint).ok());
  replay =
      std::make_unique<ReplayThread>(Config(), &context_, endpoint, checkpoint);
  Play(&episodes, &stream, 10, 100);  // chunks 2, 3: acknowledged, then lost
  ASSERT_TRUE(PumpUntilIdle(&stream));
  replay->Stop();

  // The replay comes back from the older checkpoint: it expects chunk 2.
  replay =
      std::make_unique<ReplayThread>(Config(), &context_, endpoint, checkpoint);
  Play(&episodes, &stream, 7, 100);
  stream.Flush();
  ASSERT_TRUE(PumpUntilIdle(&stream));
  replay->Stop();
  const proto::ReplayStats stats = replay->table().Stats();
  EXPECT_EQ(stats.size(), 17u);  // 10 restored + 7 renumbered
  EXPECT_EQ(stream.counters().chunks_lost_by_replay, 2u);
  EXPECT_EQ(stream.counters().transitions_acked, 27u);
  EXPECT_NE(log_.str().find("chunks 2..3 were acknowledged before"),
            std::string::npos)
      << log_.str();
}

TEST_F(ExperienceStreamTest, RateLimitedInsertsWaitAndLoseNothing) {
  proto::RunConfig config = Config();
  config.mutable_replay()->set_min_size_to_sample(5);
  config.mutable_replay()->set_samples_per_insert(1);
  config.mutable_replay()->set_samples_per_insert_tolerance(10);
  ReplayThread replay(config, &context_);
  transport::Socket socket = Dealer(replay.endpoint());
  transport::Socket learner = Dealer(replay.endpoint());
  ExperienceStream stream(PatientOptions(), &socket, &log_);
  Episodes episodes(&stream);
  // Without samples the limiter stops inserts early: the stream fills up.
  // (It can also be full for a moment while acks are slow, as under a
  // sanitizer: step on until the limiter has said RETRY_LATER.)
  int steps = 0;
  const auto end = std::chrono::steady_clock::now() + milliseconds(10000);
  while (!(stream.full() && stream.counters().retry_later > 0) &&
         std::chrono::steady_clock::now() < end) {
    if (!stream.full()) {
      episodes.Step(false);
      ++steps;
    }
    Status pumped = stream.Pump(milliseconds(5));
    ASSERT_TRUE(pumped.ok()) << pumped;
  }
  ASSERT_TRUE(stream.full());
  EXPECT_GT(stream.counters().retry_later, 0u);
  EXPECT_LT(stream.counters().transitions_acked, uint64_t(steps));

  // A learner sampling releases them, in order, none lost.
  uint64_t request = 0;
  while (!stream.idle() && std::chrono::steady_clock::now() < end) {
    proto::Envelope sample;
    sample.set_request_id(++request);
    sample.mutable_sample_request()->set_batch_size(1);
    sample.mutable_sample_request()->set_timeout_ms(10);
    ASSERT_TRUE(transport::SendEnvelope(&learner, sample).ok());
    ASSERT_TRUE(
        transport::ReceiveEnvelope(&learner, milliseconds(2000), 1 << 24).ok());
    ASSERT_TRUE(stream.Pump(milliseconds(5)).ok());
  }
  ASSERT_TRUE(stream.idle());
  replay.Stop();
  EXPECT_EQ(replay.table().Stats().inserts(), uint64_t(steps));
  EXPECT_EQ(replay.table().Stats().actors(0).duplicates(), 0u);
}

TEST_F(ExperienceStreamTest, TransitionsMustReferToHeldFrames) {
  transport::Socket socket = Dealer("tcp://127.0.0.1:1");
  ExperienceStream stream(Options(), &socket, &log_);
  proto::Transition t;
  for (int i = 0; i < 3; ++i) t.add_obs_frame_ids(0);
  for (int i = 0; i < 3; ++i) t.add_next_obs_frame_ids(1);
  EXPECT_EQ(stream.AddTransition(t).code(), StatusCode::kInvalidArgument);
  EXPECT_TRUE(stream.idle());
}

}  // namespace
}  // namespace xgdrl::actor
