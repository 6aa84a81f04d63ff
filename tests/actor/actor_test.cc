// The whole Actor in one process: a real replay on a thread, a test PUB
// publishing weights, a test ROUTER standing in for the learner's stats.
#include "actor/actor.h"

#include <gtest/gtest.h>

#include <atomic>
#include <sstream>
#include <thread>

#include "nn/io/proto_convert.h"
#include "tests/actor/replay_thread.h"
#include "transport/envelope.h"

namespace xgdrl::actor {
namespace {

using std::chrono::milliseconds;

TEST(ActorTest, StreamsEveryStepSwitchesWeightsAndReportsEpisodes) {
  transport::Context context;
  proto::RunConfig config = testing::SmokeConfig();
  config.mutable_env()->set_max_frames(30);  // 10 agent steps per episode
  config.mutable_actor()->set_max_episodes(3);
  config.mutable_actor()->set_chunk_transitions(4);
  config.mutable_replay()->set_samples_per_insert(0);
  config.mutable_replay()->set_min_size_to_sample(1);
  // Every step acts with the published net (no race with the SUB's join).
  config.mutable_actor()->set_first_weights_wait_ms(10000);
  testing::ReplayThread replay(config, &context);

  auto pub = transport::Socket::Create(&context, transport::SocketKind::kPub);
  auto stats =
      transport::Socket::Create(&context, transport::SocketKind::kRouter);
  ASSERT_TRUE(pub.ok() && stats.ok());
  ASSERT_TRUE(pub->Bind("tcp://127.0.0.1:*").ok());
  ASSERT_TRUE(stats->Bind("tcp://127.0.0.1:*").ok());
  config.mutable_endpoints()->set_replay(replay.endpoint());
  config.mutable_endpoints()->set_weights(*pub->LastEndpoint());
  config.mutable_endpoints()->set_learner_stats(*stats->LastEndpoint());

  auto net = nn::Network::Create(nn::PaperQConfig(), 5);
  ASSERT_TRUE(net.ok());
  proto::Envelope weights;
  weights.mutable_weights()->set_version(1);
  weights.mutable_weights()->set_learner_step(10);
  weights.mutable_weights()->set_network(
      nn::WeightsToProto(**net).SerializeAsString());
  const std::string weights_bytes = transport::EncodeEnvelope(weights);

  std::ostringstream log;
  ActorSummary summary;
  StreamCounters counters;
  Status run;
  std::atomic<bool> done{false};
  // The env's GL context belongs to the thread that creates it.
  std::thread worker([&] {
    ActorOptions options;
    options.actor_id = 2;
    options.incarnation = 1;
    options.log = &log;
    auto actor = Actor::Create(config, options, &context);
    if (!actor.ok()) {
      run = actor.status();
    } else {
      run = (*actor)->Run([] { return false; });
      summary = (*actor)->summary();
      counters = (*actor)->stream().counters();
    }
    done = true;
  });
  while (!done) {
    ASSERT_TRUE(pub->Send(weights_bytes).ok());
    std::this_thread::sleep_for(milliseconds(20));  // republish cadence
  }
  worker.join();
  ASSERT_TRUE(run.ok()) << run << "\n" << log.str();
  replay.Stop();

  EXPECT_EQ(summary.episodes, 3u);
  EXPECT_EQ(summary.agent_steps, 30u);
  EXPECT_EQ(summary.env_frames, 90u);
  EXPECT_EQ(summary.weights_version, 1u);
  EXPECT_EQ(summary.weights_installed, 1u);
  EXPECT_EQ(counters.transitions_acked, 30u);
  const proto::ReplayStats rs = replay.table().Stats();
  EXPECT_EQ(rs.inserts(), 30u);
  ASSERT_EQ(rs.actors_size(), 1);
  EXPECT_EQ(rs.actors(0).actor_id(), 2u);
  EXPECT_EQ(rs.actors(0).incarnation(), 1u);
  // Every transition carries the lap left at s and s' (10 agent steps from
  // the start: nearly the whole lap).
  auto sampled = replay.mutable_table()->Sample(30);
  ASSERT_TRUE(sampled.ok()) << sampled.status();
  for (const proto::SampledItem& item : sampled->items()) {
    ASSERT_TRUE(item.has_lap_left() && item.has_next_lap_left());
    EXPECT_GT(item.lap_left(), 0.9f);
    EXPECT_LT(item.lap_left(), 1.0f);
    EXPECT_GT(item.next_lap_left(), 0.9f);
  }

  std::vector<proto::EpisodeStats> episodes;
  while (true) {
    auto m = stats->ReceiveRouted(milliseconds(200));
    if (!m.ok()) break;
    auto e = transport::DecodeEnvelope(m->frames.back().data(),
                                       m->frames.back().size(), 1 << 20);
    ASSERT_TRUE(e.ok() && e->has_episode_stats());
    episodes.push_back(e->episode_stats());
  }
  ASSERT_EQ(episodes.size(), 3u);
  for (uint32_t i = 0; i < 3; ++i) {
    EXPECT_EQ(episodes[i].episode(), i);
    EXPECT_EQ(episodes[i].actor_id(), 2u);
    EXPECT_EQ(episodes[i].length(), 10u);
    EXPECT_EQ(episodes[i].frames(), 30u);
    EXPECT_GT(episodes[i].tiles_total(), 0u);
    // The net was installed before the first episode ended (the actor
    // waited for it): every episode has a mean Q.
    EXPECT_EQ(episodes[i].weights_version(), 1u);
    EXPECT_TRUE(episodes[i].has_mean_q());
  }
  // The smoke schedule: 1.0 x 0.99 per step.
  EXPECT_NEAR(episodes[2].epsilon(), std::pow(0.99, 30), 1e-12);
  EXPECT_FALSE(episodes[2].has_mean_p_learning());  // no P-network sent
  EXPECT_NE(log.str().find("weights 1 (learner step 10)"), std::string::npos);
}

// Runs an actor whose weights PUB never publishes; returns Run's status.
Status RunWithoutWeights(uint32_t wait_ms, bool stop, ActorSummary* summary) {
  transport::Context context;
  proto::RunConfig config = testing::SmokeConfig();
  config.mutable_actor()->set_max_episodes(1);
  config.mutable_actor()->set_first_weights_wait_ms(wait_ms);
  testing::ReplayThread replay(config, &context);
  auto pub = transport::Socket::Create(&context, transport::SocketKind::kPub);
  auto stats =
      transport::Socket::Create(&context, transport::SocketKind::kRouter);
  if (!pub.ok() || !stats.ok()) return InternalError("sockets");
  XG_RETURN_IF_ERROR(pub->Bind("tcp://127.0.0.1:*"));
  XG_RETURN_IF_ERROR(stats->Bind("tcp://127.0.0.1:*"));
  config.mutable_endpoints()->set_replay(replay.endpoint());
  config.mutable_endpoints()->set_weights(*pub->LastEndpoint());
  config.mutable_endpoints()->set_learner_stats(*stats->LastEndpoint());
  std::ostringstream log;
  Status run;
  // On its own thread, as above: the env's GL context is that thread's.
  std::thread worker([&] {
    ActorOptions options;
    options.actor_id = 1;
    options.log = &log;
    auto actor = Actor::Create(config, options, &context);
    if (!actor.ok()) {
      run = actor.status();
      return;
    }
    run = (*actor)->Run([stop] { return stop; });
    *summary = (*actor)->summary();
  });
  worker.join();
  replay.Stop();
  return run;
}

TEST(ActorTest, WithoutFirstWeightsInTimeRunFailsBeforeAnyStep) {
  ActorSummary summary;
  const auto start = std::chrono::steady_clock::now();
  Status run = RunWithoutWeights(300, /*stop=*/false, &summary);
  const auto waited = std::chrono::steady_clock::now() - start;
  EXPECT_EQ(run.code(), StatusCode::kDeadlineExceeded) << run;
  EXPECT_NE(run.message().find("actor.first_weights_wait_ms"),
            std::string::npos)
      << run;
  EXPECT_GE(waited, milliseconds(300));
  EXPECT_EQ(summary.agent_steps, 0u);
}

TEST(ActorTest, AStopWhileWaitingForWeightsEndsRunCleanly) {
  ActorSummary summary;
  Status run = RunWithoutWeights(60000, /*stop=*/true, &summary);
  EXPECT_TRUE(run.ok()) << run;
  EXPECT_EQ(summary.agent_steps, 0u);
  EXPECT_EQ(summary.episodes, 0u);
}

}  // namespace
}  // namespace xgdrl::actor
