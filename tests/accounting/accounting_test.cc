// Transition accounting: the identity produced = stored + lost, with each
// lost transition placed where it was, for clean stops, kills and a replay
// that lost what it had acknowledged; and what does not add up is reported.
#include "accounting/accounting.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>

#include "accounting/actor_counters.h"
#include "common/counter_file.h"

namespace xgdrl::accounting {
namespace {

struct Counts {
  uint32_t actor = 0;
  uint64_t incarnation = 0;
  uint64_t produced = 0, handed = 0, sealed = 0, acked = 0;
  bool clean = false;
};

std::vector<uint64_t> Counters(const Counts& c) {
  std::vector<uint64_t> v(kNumActorCounters, 0);
  v[kActorId] = c.actor;
  v[kIncarnation] = c.incarnation;
  v[kAgentSteps] = c.produced;
  v[kStreamTransitions] = c.handed;
  v[kSealedTransitions] = c.sealed;
  v[kAckedTransitions] = c.acked;
  v[kStoppedCleanly] = c.clean ? 1 : 0;
  return v;
}

proto::ReplayStats Replay(
    const std::vector<std::tuple<uint32_t, uint64_t, uint64_t>>& streams,
    uint64_t evicted) {
  proto::ReplayStats s;
  uint64_t inserts = 0;
  for (const auto& [actor, incarnation, stored] : streams) {
    proto::ActorCounts* a = s.add_actors();
    a->set_actor_id(actor);
    a->set_incarnation(incarnation);
    a->set_transitions(stored);
    inserts += stored;
  }
  s.set_inserts(inserts);
  s.set_evictions(evicted);
  s.set_size(inserts - evicted);
  return s;
}

TEST(AccountingTest, CleanStopsKillsAndAReplayThatLostAcknowledgedChunks) {
  const std::vector<std::vector<uint64_t>> counters = {
      // Stopped mid-episode: two steps still in the 3-step window.
      Counters({0, 0, 100, 98, 98, 98, true}),
      // Killed: 1 in the window, 9 buffered, 40 sealed and unacknowledged,
      // of which the replay stored 20 (their acks were in flight).
      Counters({1, 0, 200, 199, 190, 150, false}),
      // Acknowledged 150, but the replay (restarted without them) has 100.
      Counters({1, 1, 195, 195, 190, 150, false}),
  };
  const proto::RunAccounting a =
      Reconcile(counters, Replay({{0, 0, 98}, {1, 0, 170}, {1, 1, 100}}, 60));
  EXPECT_TRUE(a.balanced()) << Describe(a);
  EXPECT_EQ(a.produced(), 495u);
  EXPECT_EQ(a.stored(), 368u);
  EXPECT_EQ(a.lost(), 127u);
  EXPECT_EQ(a.lost_at_stops().in_n_step_window(), 2u);
  EXPECT_EQ(a.lost_at_stops().total(), 2u);
  EXPECT_EQ(a.lost_at_kills().in_n_step_window(), 1u);
  EXPECT_EQ(a.lost_at_kills().buffered(), 9u + 5u);
  EXPECT_EQ(a.lost_at_kills().unacknowledged(), 20u + 40u);
  EXPECT_EQ(a.lost_at_kills().lost_by_replay(), 50u);
  EXPECT_EQ(a.replay_inserts(), 368u);
  EXPECT_EQ(a.replay_resident() + a.replay_evicted(), 368u);
  ASSERT_EQ(a.incarnations_size(), 3);
  EXPECT_TRUE(a.incarnations(0).stopped_cleanly());
  EXPECT_EQ(a.incarnations(1).unacknowledged(), 20u);
}

TEST(AccountingTest, WhatDoesNotAddUpIsReported) {
  // The replay holds more than the actor sealed; a stream the replay never
  // saw; inserts from a stream without a counter file are not a problem.
  const proto::RunAccounting a =
      Reconcile({Counters({0, 0, 10, 10, 10, 10, true}),
                 Counters({1, 0, 5, 5, 5, 0, false})},
                Replay({{0, 0, 12}, {9, 0, 7}}, 0));
  EXPECT_FALSE(a.balanced());
  EXPECT_EQ(a.inserts_from_other_streams(), 7u);
  ASSERT_GE(a.problems_size(), 2);
  const std::string text = Describe(a);
  EXPECT_NE(text.find("actor 0 incarnation 0: the replay stored more"),
            std::string::npos)
      << text;
  EXPECT_NE(text.find("actor 1 incarnation 0: the replay has no count"),
            std::string::npos)
      << text;
  // The replay's own identity.
  proto::ReplayStats broken = Replay({{0, 0, 10}}, 0);
  broken.set_size(9);
  EXPECT_FALSE(
      Reconcile({Counters({0, 0, 10, 10, 10, 10, true})}, broken).balanced());
  EXPECT_FALSE(Reconcile({{1, 2, 3}}, Replay({}, 0)).balanced());  // short
}

TEST(AccountingTest, RunDirectoryFilesAreRead) {
  const std::filesystem::path dir =
      std::filesystem::path(::testing::TempDir()) /
      ("xgdrl_accounting_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir / "accounting");
  EXPECT_EQ(AccountRunDir(dir.string()).status().code(), StatusCode::kNotFound);
  {
    auto file = CounterFile::Create(
        (dir / "accounting" / ActorCounterFileName(2, 3)).string(),
        kNumActorCounters);
    ASSERT_TRUE(file.ok()) << file.status();
    const std::vector<uint64_t> v = Counters({2, 3, 50, 49, 48, 40, false});
    for (int i = 0; i < kNumActorCounters; ++i) (*file)->Set(i, v[i]);
  }
  std::ofstream(dir / "accounting" / "replay_stats.json")
      << R"({"size": "45", "inserts": "45", "actors": [)"
      << R"({"actor_id": 2, "incarnation": "3", "transitions": "45"}]})";
  auto a = AccountRunDir(dir.string());
  ASSERT_TRUE(a.ok()) << a.status();
  EXPECT_TRUE(a->balanced()) << Describe(*a);
  // 48 sealed, 40 acknowledged when killed, 45 stored: 3 never arrived.
  EXPECT_EQ(a->lost_at_kills().unacknowledged(), 3u);
  EXPECT_EQ(a->incarnations(0).stored(), 45u);
  EXPECT_NE(ToJson(*a).find("\"produced\": \"50\""), std::string::npos)
      << ToJson(*a);
  std::ofstream(dir / "accounting" / "replay_stats.json") << "{ not json";
  EXPECT_EQ(AccountRunDir(dir.string()).status().code(), StatusCode::kDataLoss);
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace xgdrl::accounting
