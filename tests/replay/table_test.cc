#include "replay/table.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>
#include <limits>

#include "tests/replay/chunk_builder.h"
#include "transport/frame_codec.h"

namespace xgdrl::replay {
namespace {

using testing::ChunkBuilder;
using testing::FramePixels;

constexpr uint32_t kStack = 3;
constexpr uint32_t kSize = 16;  // small frames keep the tests fast

TableOptions SmallOptions(uint64_t capacity) {
  TableOptions o;
  o.capacity = capacity;
  o.state.frame_stack = kStack;
  o.state.frame_size = kSize;
  o.min_size_to_sample = 1;
  o.max_chunk_transitions = 100;
  o.max_batch_size = 256;
  o.seed = 99;
  return o;
}

std::vector<uint8_t> ExpectedStack(
    const google::protobuf::RepeatedField<uint64_t>& ids) {
  std::vector<uint8_t> out;
  for (uint64_t id : ids) {
    auto p = FramePixels(id, kSize);
    out.insert(out.end(), p.begin(), p.end());
  }
  return out;
}

TEST(TableTest, SampledStacksEqualWhatWasSentIncludingEpisodeStarts) {
  Table table(SmallOptions(100));
  ChunkBuilder actor(1, 0, kStack, kSize);
  // Episodes of 4 steps: stacks at each start repeat the first frame.
  proto::TransitionChunk chunk = actor.MakeChunk(10, 4);
  EXPECT_EQ(chunk.transitions(0).obs_frame_ids(0),
            chunk.transitions(0).obs_frame_ids(2));
  EXPECT_EQ(chunk.transitions(4).obs_frame_ids(0),
            chunk.transitions(4).obs_frame_ids(2));
  EXPECT_TRUE(chunk.transitions(3).terminal());
  auto ack = table.InsertChunk(chunk);
  ASSERT_TRUE(ack.ok()) << ack.status();
  EXPECT_EQ(ack->result(), proto::ChunkAck::STORED);
  EXPECT_EQ(table.size(), 10u);
  // 10 steps in 3 episodes -> 3 first frames + 10 next frames.
  EXPECT_EQ(table.num_frames(), 13u);

  auto batch = table.Sample(200);
  ASSERT_TRUE(batch.ok()) << batch.status();
  std::vector<bool> seen(10, false);
  for (const proto::SampledItem& item : batch->items()) {
    ASSERT_LT(item.key(), 10u);
    seen[item.key()] = true;
    const proto::Transition& sent = chunk.transitions(item.key());
    std::vector<uint8_t> obs, next;
    ASSERT_TRUE(transport::DecodeStack(*batch, item.obs_frame_indices(), kSize,
                                       kSize, &obs)
                    .ok());
    ASSERT_TRUE(transport::DecodeStack(*batch, item.next_obs_frame_indices(),
                                       kSize, kSize, &next)
                    .ok());
    EXPECT_EQ(obs, ExpectedStack(sent.obs_frame_ids())) << item.key();
    EXPECT_EQ(next, ExpectedStack(sent.next_obs_frame_ids())) << item.key();
    EXPECT_EQ(item.action(), sent.action());
    EXPECT_EQ(item.reward(), sent.reward());
    EXPECT_EQ(item.terminal(), sent.terminal());
    EXPECT_EQ(item.step(), sent.step());
    EXPECT_FLOAT_EQ(item.importance_weight(), 1.0f);  // uniform
  }
  for (bool s : seen) EXPECT_TRUE(s);
  // Each distinct frame is sent once per batch.
  EXPECT_LE(batch->frames_size(), 13);
}

TEST(TableTest, FifoEvictionFreesFramesNoLiveTransitionUses) {
  Table table(SmallOptions(8));
  ChunkBuilder actor(1, 0, kStack, kSize, proto::FRAME_RAW_GRAY8);
  for (int c = 0; c < 5; ++c) {
    auto ack = table.InsertChunk(actor.MakeChunk(5, 1000));
    ASSERT_TRUE(ack.ok()) << ack.status();
  }
  EXPECT_EQ(table.size(), 8u);
  EXPECT_EQ(table.oldest_key(), 17u);
  EXPECT_EQ(table.next_key(), 25u);
  // One long episode: transition k uses frames k-2..k+1 (clamped at 0), so
  // 8 live transitions 17..24 refer to frames 15..25.
  EXPECT_EQ(table.num_frames(), 11u);
  proto::ReplayStats stats = table.Stats();
  EXPECT_EQ(stats.evictions(), 17u);
  EXPECT_EQ(stats.inserts(), 25u);
  ASSERT_EQ(stats.actors_size(), 1);
  EXPECT_EQ(stats.actors(0).transitions(), 25u);
  // Raw frames are PNG-compressed for storage (compress_frames default).
  EXPECT_LT(table.BytesPerTransition(), kStack * 2 * kSize * kSize * 4.0);
}

TEST(TableTest, DuplicatesOutOfOrderAndNewIncarnations) {
  Table table(SmallOptions(100));
  ChunkBuilder actor(3, 0, kStack, kSize);
  proto::TransitionChunk c0 = actor.MakeChunk(4, 100);
  proto::TransitionChunk c1 = actor.MakeChunk(4, 100);
  proto::TransitionChunk c2 = actor.MakeChunk(4, 100);
  EXPECT_EQ(table.InsertChunk(c0)->result(), proto::ChunkAck::STORED);
  auto gap = table.InsertChunk(c2);
  EXPECT_EQ(gap->result(), proto::ChunkAck::OUT_OF_ORDER);
  EXPECT_EQ(gap->expected_sequence(), 1u);
  EXPECT_EQ(table.InsertChunk(c1)->result(), proto::ChunkAck::STORED);
  EXPECT_EQ(table.InsertChunk(c1)->result(), proto::ChunkAck::DUPLICATE);
  EXPECT_EQ(table.InsertChunk(c0)->result(), proto::ChunkAck::DUPLICATE);
  EXPECT_EQ(table.InsertChunk(c2)->result(), proto::ChunkAck::STORED);
  EXPECT_EQ(table.size(), 12u);
  // A restarted actor (new incarnation) starts a fresh stream.
  ChunkBuilder restarted(3, 1, kStack, kSize);
  EXPECT_EQ(table.InsertChunk(restarted.MakeChunk(4, 100))->result(),
            proto::ChunkAck::STORED);
  EXPECT_EQ(table.size(), 16u);
  proto::ReplayStats stats = table.Stats();
  ASSERT_EQ(stats.actors_size(), 2);
  EXPECT_EQ(stats.actors(0).duplicates(), 2u);
  EXPECT_EQ(stats.actors(0).next_sequence(), 3u);
}

// A replay with no state for a stream starts it at the oldest chunk the
// actor holds unacknowledged, not at the first chunk that arrives: chunk 5
// lost with a dead connection and chunk 6 arriving first must not make 6's
// STORED ack (cumulative at the actor) acknowledge 5 as well. Before the
// fix, ExperienceStreamTest.FreshReplayAfterARestartTakesTheStreamOn lost a
// chunk that way now and then.
TEST(TableTest, AFreshStreamStartsAtTheActorsOldestUnackedChunk) {
  Table table(SmallOptions(100));
  ChunkBuilder actor(3, 0, kStack, kSize);
  std::vector<proto::TransitionChunk> c;
  for (int i = 0; i < 7; ++i) c.push_back(actor.MakeChunk(2, 100));
  for (proto::TransitionChunk& chunk : c) chunk.set_first_unacked_sequence(5);
  auto early = table.InsertChunk(c[6]);
  ASSERT_TRUE(early.ok()) << early.status();
  EXPECT_EQ(early->result(), proto::ChunkAck::OUT_OF_ORDER);
  EXPECT_EQ(early->expected_sequence(), 5u);
  EXPECT_EQ(table.InsertChunk(c[5])->result(), proto::ChunkAck::STORED);
  EXPECT_EQ(table.InsertChunk(c[6])->result(), proto::ChunkAck::STORED);
  EXPECT_EQ(table.size(), 4u);
  // A first_unacked_sequence after the chunk's own is refused.
  ChunkBuilder other(4, 0, kStack, kSize);
  proto::TransitionChunk bad = other.MakeChunk(2, 100);
  bad.set_first_unacked_sequence(bad.sequence() + 1);
  EXPECT_EQ(table.InsertChunk(bad).status().code(),
            StatusCode::kInvalidArgument);
  // Without the field (older actors) the stream starts at the chunk.
  ChunkBuilder old(5, 0, kStack, kSize);
  old.MakeChunk(2, 100);
  EXPECT_EQ(table.InsertChunk(old.MakeChunk(2, 100))->result(),
            proto::ChunkAck::STORED);
  EXPECT_EQ(table.size(), 6u);
}

// A flood of new streams (finding: 65,536 fake streams locked the real
// actors out) only pushes out the least recently seen streams.
TEST(TableTest, AFloodOfNewStreamsDoesNotLockOutARecentlySeenActor) {
  Table table(SmallOptions(50));
  ChunkBuilder real(7, 0, kStack, kSize);
  ASSERT_EQ(table.InsertChunk(real.MakeChunk(1, 100))->result(),
            proto::ChunkAck::STORED);
  uint32_t fake_id = 1000;
  auto flood = [&](size_t streams) {
    for (size_t i = 0; i < streams; ++i) {
      ChunkBuilder fake(fake_id++, 0, kStack, kSize);
      ASSERT_TRUE(table.InsertChunk(fake.MakeChunk(1, 100)).ok());
    }
  };
  flood(Table::kMaxStreams - 10);
  ASSERT_EQ(table.InsertChunk(real.MakeChunk(1, 100))->result(),
            proto::ChunkAck::STORED);
  flood(Table::kMaxStreams - 10);  // the oldest fakes are forgotten
  EXPECT_EQ(table.InsertChunk(real.MakeChunk(1, 100))->result(),
            proto::ChunkAck::STORED);
  EXPECT_LE(static_cast<size_t>(table.Stats().actors_size()),
            Table::kMaxStreams);
  // 1 + 2 (kMaxStreams - 10) streams were seen; kMaxStreams are kept.
  EXPECT_EQ(table.Stats().forgotten_streams(), Table::kMaxStreams - 19);
}

TEST(TableTest, TheLargestSequenceIsRefusedSoNothingWrapsAround) {
  Table table(SmallOptions(50));
  ChunkBuilder actor(2, 0, kStack, kSize);
  proto::TransitionChunk last = actor.MakeChunk(2, 100);
  last.set_sequence(std::numeric_limits<uint64_t>::max());
  EXPECT_EQ(table.InsertChunk(last).status().code(),
            StatusCode::kInvalidArgument);
  proto::TransitionChunk first = actor.MakeChunk(2, 100);
  first.set_sequence(0);
  EXPECT_EQ(table.InsertChunk(first)->result(), proto::ChunkAck::STORED);
  EXPECT_EQ(table.InsertChunk(first)->result(), proto::ChunkAck::DUPLICATE);
  EXPECT_EQ(table.size(), 2u);
}

TEST(TableTest, RateLimiterAnswersRetryLaterAndHoldsSamples) {
  TableOptions o = SmallOptions(1000);
  o.min_size_to_sample = 8;
  o.samples_per_insert = 2;
  o.samples_per_insert_tolerance = 8;
  Table table(o);
  ChunkBuilder actor(1, 0, kStack, kSize);
  EXPECT_FALSE(table.CanSample(1));
  proto::TransitionChunk warm = actor.MakeChunk(8, 100);
  EXPECT_EQ(table.InsertChunk(warm)->result(), proto::ChunkAck::STORED);
  EXPECT_TRUE(table.CanSample(8));
  EXPECT_FALSE(table.CanSample(9));
  proto::TransitionChunk c1 = actor.MakeChunk(4, 100);  // error 0 + 8 <= 8
  EXPECT_EQ(table.InsertChunk(c1)->result(), proto::ChunkAck::STORED);
  proto::TransitionChunk c2 = actor.MakeChunk(4, 100);
  auto held = table.InsertChunk(c2);
  EXPECT_EQ(held->result(), proto::ChunkAck::RETRY_LATER);
  EXPECT_EQ(table.size(), 12u);
  ASSERT_TRUE(table.Sample(16).ok());
  EXPECT_EQ(table.InsertChunk(c2)->result(), proto::ChunkAck::STORED);
  // A stopping actor's chunks pass the limiter: a stopped learner samples
  // no more, and a clean stop must not lose the actor's last chunks.
  proto::TransitionChunk c3 = actor.MakeChunk(4, 100);
  proto::TransitionChunk c4 = actor.MakeChunk(4, 100);
  EXPECT_EQ(table.InsertChunk(c3)->result(), proto::ChunkAck::STORED);
  EXPECT_EQ(table.InsertChunk(c4)->result(), proto::ChunkAck::RETRY_LATER);
  c4.set_draining(true);
  EXPECT_EQ(table.InsertChunk(c4)->result(), proto::ChunkAck::STORED);
  EXPECT_EQ(table.size(), 24u);
  // A chunk the limiter can never admit is an error, not an endless retry.
  proto::TransitionChunk huge = actor.MakeChunk(9, 100);
  EXPECT_EQ(table.InsertChunk(huge).status().code(),
            StatusCode::kInvalidArgument);
}

TEST(TableTest, MalformedChunksAreRejectedAndNothingIsStored) {
  Table table(SmallOptions(100));
  ChunkBuilder actor(1, 0, kStack, kSize);
  const proto::TransitionChunk good = actor.MakeChunk(3, 100);
  std::vector<proto::TransitionChunk> bad(6, good);
  bad[0].mutable_transitions(1)->mutable_obs_frame_ids()->RemoveLast();
  bad[1].mutable_transitions(0)->set_next_obs_frame_ids(0, 12345);
  bad[2].mutable_transitions(2)->set_action(12);
  bad[3].mutable_frames(0)->set_height(kSize + 1);
  bad[4].mutable_frames(1)->set_data("not a png at all, not at all");
  bad[5].clear_transitions();
  for (size_t i = 0; i < bad.size(); ++i) {
    auto ack = table.InsertChunk(bad[i]);
    EXPECT_EQ(ack.status().code(), StatusCode::kInvalidArgument) << i;
  }
  EXPECT_EQ(table.size(), 0u);
  EXPECT_EQ(table.num_frames(), 0u);
  EXPECT_EQ(table.InsertChunk(good)->result(), proto::ChunkAck::STORED);
}

// Finding 2 of the "Reliability" issue: a PNG with a valid header and
// garbage data was stored and failed every batch that sampled it.
TEST(TableTest, FramesAreDecodedWholeBeforeTheyAreStored) {
  Table table(SmallOptions(100));
  ChunkBuilder actor(1, 0, kStack, kSize);
  proto::TransitionChunk chunk = actor.MakeChunk(3, 100);
  proto::Frame* f = chunk.mutable_frames(0);
  const std::vector<uint8_t> pixels = FramePixels(f->frame_id(), kSize);
  ASSERT_TRUE(transport::EncodeGrayFrame(pixels.data(), kSize, kSize,
                                         proto::FRAME_PNG_GRAY8, 6, f)
                  .ok());
  proto::TransitionChunk garbage = chunk;
  std::string png = garbage.frames(0).data();
  ASSERT_GT(png.size(), 40u);
  for (size_t i = 33; i < png.size(); ++i) png[i] = 'x';  // after the IHDR
  garbage.mutable_frames(0)->set_data(png);
  EXPECT_EQ(table.InsertChunk(garbage).status().code(),
            StatusCode::kInvalidArgument);
  proto::TransitionChunk huge = chunk;
  huge.mutable_frames(0)->mutable_data()->append(8 * kSize * kSize + 2048,
                                                 '\0');
  EXPECT_EQ(table.InsertChunk(huge).status().code(),
            StatusCode::kInvalidArgument);
  EXPECT_EQ(table.size(), 0u);
  EXPECT_EQ(table.InsertChunk(chunk)->result(), proto::ChunkAck::STORED);
}

// Frames are decoded only when a chunk is to be stored: a chunk held back
// by the rate limiter (it comes back again and again) costs no decode, so
// a garbage PNG is answered RETRY_LATER first and refused only once it
// would pass; the refused chunk leaves no stream behind.
TEST(TableTest, RateLimitedChunksAreDecodedOnlyWhenStored) {
  TableOptions o = SmallOptions(100);
  o.samples_per_insert = 2;
  o.min_size_to_sample = 8;
  o.samples_per_insert_tolerance = 8;
  Table table(o);
  ChunkBuilder actor(1, 0, kStack, kSize);
  proto::TransitionChunk warm = actor.MakeChunk(8, 100);
  ASSERT_EQ(table.InsertChunk(warm)->result(), proto::ChunkAck::STORED);
  proto::TransitionChunk c1 = actor.MakeChunk(4, 100);
  ASSERT_EQ(table.InsertChunk(c1)->result(), proto::ChunkAck::STORED);
  proto::TransitionChunk next = actor.MakeChunk(4, 100);
  proto::Frame* f = next.mutable_frames(0);
  const std::vector<uint8_t> pixels = FramePixels(f->frame_id(), kSize);
  ASSERT_TRUE(transport::EncodeGrayFrame(pixels.data(), kSize, kSize,
                                         proto::FRAME_PNG_GRAY8, 6, f)
                  .ok());
  proto::TransitionChunk garbage = next;
  std::string png = garbage.frames(0).data();
  for (size_t i = 33; i < png.size(); ++i) png[i] = 'x';  // after the IHDR
  garbage.mutable_frames(0)->set_data(png);
  EXPECT_EQ(table.InsertChunk(garbage)->result(), proto::ChunkAck::RETRY_LATER);
  ASSERT_TRUE(table.Sample(16).ok());
  EXPECT_EQ(table.InsertChunk(garbage).status().code(),
            StatusCode::kInvalidArgument);
  EXPECT_EQ(table.size(), 12u);
  EXPECT_EQ(table.InsertChunk(next)->result(), proto::ChunkAck::STORED);
  EXPECT_EQ(table.size(), 16u);

  EXPECT_EQ(table.Stats().actors_size(), 1);

  // A new stream whose first chunk is refused is forgotten.
  Table open(SmallOptions(100));  // no rate limit
  ChunkBuilder stranger(2, 0, kStack, kSize);
  proto::TransitionChunk bad = stranger.MakeChunk(2, 100);
  bad.mutable_frames(0)->set_data(png);
  bad.mutable_frames(0)->set_encoding(proto::FRAME_PNG_GRAY8);
  EXPECT_EQ(open.InsertChunk(bad).status().code(),
            StatusCode::kInvalidArgument);
  EXPECT_EQ(open.Stats().actors_size(), 0);
}

TEST(TableTest, PrioritiesSteerSamplingAndEvictedKeysAreIgnored) {
  TableOptions o = SmallOptions(10);
  o.prioritized = true;
  o.priority_exponent = 1.0;
  o.importance_exponent = 1.0;
  Table table(o);
  ChunkBuilder actor(1, 0, kStack, kSize);
  ASSERT_TRUE(table.InsertChunk(actor.MakeChunk(10, 100)).ok());
  proto::PriorityUpdate update;
  for (uint64_t k = 0; k < 10; ++k) {
    update.add_keys(k);
    update.add_priorities(k == 7 ? 91.0f : 1.0f);  // 91 / (91 + 9) = 0.91
  }
  auto ack = table.UpdatePriorities(update);
  ASSERT_TRUE(ack.ok());
  EXPECT_EQ(ack->updated(), 10u);
  auto batch = table.Sample(256);
  ASSERT_TRUE(batch.ok());
  int sevens = 0;
  for (const auto& item : batch->items()) {
    if (item.key() == 7) {
      ++sevens;
      EXPECT_NEAR(item.probability(), 0.91, 1e-9);
      EXPECT_NEAR(item.importance_weight(), 0.01f / 0.91f, 1e-6);
    } else {
      EXPECT_FLOAT_EQ(item.importance_weight(), 1.0f);
    }
  }
  EXPECT_GT(sevens, 200);  // expected 233, sigma 4.6
  // Evict keys 0..4; updating them is ignored, the rest applies.
  ASSERT_TRUE(table.InsertChunk(actor.MakeChunk(5, 100)).ok());
  proto::PriorityUpdate stale;
  stale.add_keys(2);
  stale.add_priorities(5);
  stale.add_keys(12);
  stale.add_priorities(5);
  auto stale_ack = table.UpdatePriorities(stale);
  EXPECT_EQ(stale_ack->updated(), 1u);
  EXPECT_EQ(stale_ack->ignored_keys(), 1u);
  proto::PriorityUpdate nan;
  nan.add_keys(12);
  nan.add_priorities(std::nanf(""));
  EXPECT_FALSE(table.UpdatePriorities(nan).ok());
}

// Multi-step transitions keep their span through sampling and checkpoints,
// and an absurd span is refused.
TEST(TableTest, BootstrapStepsSurviveSamplingAndCheckpoints) {
  const std::string path = ::testing::TempDir() + "/replay_nstep_test.ckpt";
  Table table(SmallOptions(50));
  ChunkBuilder actor(1, 0, kStack, kSize);
  proto::TransitionChunk chunk = actor.MakeChunk(10, 100);
  for (int i = 0; i < chunk.transitions_size(); ++i) {
    chunk.mutable_transitions(i)->set_bootstrap_steps(i % 3 + 1);
  }
  chunk.mutable_transitions(9)->clear_bootstrap_steps();  // 0 means 1
  ASSERT_TRUE(table.InsertChunk(chunk).ok());
  auto check = [&](Table* t) {
    auto batch = t->Sample(64);
    ASSERT_TRUE(batch.ok());
    for (const auto& item : batch->items()) {
      const uint32_t expected = item.key() == 9 ? 1 : item.key() % 3 + 1;
      EXPECT_EQ(item.bootstrap_steps(), expected) << item.key();
    }
  };
  check(&table);
  ASSERT_TRUE(table.SaveCheckpoint(path).ok());
  Table restored(SmallOptions(50));
  ASSERT_TRUE(restored.RestoreCheckpoint(path).ok());
  check(&restored);
  proto::TransitionChunk bad = actor.MakeChunk(2, 100);
  bad.mutable_transitions(0)->set_bootstrap_steps(Table::kMaxBootstrapSteps +
                                                  1);
  EXPECT_EQ(table.InsertChunk(bad).status().code(),
            StatusCode::kInvalidArgument);
  std::remove(path.c_str());
}

TEST(TableTest, TheLapLeftSurvivesSamplingAndCheckpointsWhenSent) {
  const std::string path = ::testing::TempDir() + "/replay_lap_left_test.ckpt";
  Table table(SmallOptions(50));
  ChunkBuilder actor(1, 0, kStack, kSize);
  proto::TransitionChunk chunk = actor.MakeChunk(10, 100);
  for (int i = 0; i < 9; ++i) {  // transition 9 has none
    chunk.mutable_transitions(i)->set_lap_left(0.1f * i);
    chunk.mutable_transitions(i)->set_next_lap_left(0.1f * i + 0.05f);
  }
  ASSERT_TRUE(table.InsertChunk(chunk).ok());
  auto check = [&](Table* t) {
    auto batch = t->Sample(64);
    ASSERT_TRUE(batch.ok());
    for (const auto& item : batch->items()) {
      if (item.key() == 9) {
        EXPECT_FALSE(item.has_lap_left() || item.has_next_lap_left());
      } else {
        EXPECT_FLOAT_EQ(item.lap_left(), 0.1f * item.key());
        EXPECT_FLOAT_EQ(item.next_lap_left(), 0.1f * item.key() + 0.05f);
      }
    }
  };
  check(&table);
  ASSERT_TRUE(table.SaveCheckpoint(path).ok());
  Table restored(SmallOptions(50));
  ASSERT_TRUE(restored.RestoreCheckpoint(path).ok());
  check(&restored);
  for (float bad : {-0.1f, 1.5f, std::numeric_limits<float>::quiet_NaN()}) {
    proto::TransitionChunk c = actor.MakeChunk(2, 100);
    c.mutable_transitions(1)->set_next_lap_left(bad);
    EXPECT_EQ(table.InsertChunk(c).status().code(),
              StatusCode::kInvalidArgument)
        << bad;
  }
  EXPECT_EQ(table.size(), 10u);
  std::remove(path.c_str());
}

// A finite but absurd reward (the poisoning probe: 3e38) is refused whole.
TEST(TableTest, ImplausibleRewardsAreRefused) {
  Table table(SmallOptions(50));
  ChunkBuilder actor(1, 0, kStack, kSize);
  proto::TransitionChunk chunk = actor.MakeChunk(4, 100);
  chunk.mutable_transitions(2)->set_reward(3e38f);
  EXPECT_EQ(table.InsertChunk(chunk).status().code(),
            StatusCode::kInvalidArgument);
  EXPECT_EQ(table.size(), 0u);
  chunk.mutable_transitions(2)->set_reward(-100.3f);  // off the playfield
  EXPECT_TRUE(table.InsertChunk(chunk).ok());
  EXPECT_EQ(table.size(), 4u);
}

// Beta goes linearly from importance_exponent to its final value over the
// configured number of sampled items, then stays.
TEST(TableTest, ImportanceExponentIsAnnealedBySamples) {
  TableOptions o = SmallOptions(50);
  o.prioritized = true;
  o.importance_exponent = 0.4;
  o.importance_exponent_final = 1.0;
  o.importance_anneal_samples = 100;
  Table table(o);
  ChunkBuilder actor(1, 0, kStack, kSize);
  ASSERT_TRUE(table.InsertChunk(actor.MakeChunk(10, 100)).ok());
  EXPECT_DOUBLE_EQ(table.importance_exponent(), 0.4);
  ASSERT_TRUE(table.Sample(50).ok());
  EXPECT_DOUBLE_EQ(table.importance_exponent(), 0.7);
  ASSERT_TRUE(table.Sample(50).ok());
  EXPECT_DOUBLE_EQ(table.importance_exponent(), 1.0);
  ASSERT_TRUE(table.Sample(50).ok());
  EXPECT_DOUBLE_EQ(table.importance_exponent(), 1.0);
}

TEST(TableTest, CheckpointRoundTripRestoresItemsFramesStreamsAndCounters) {
  const std::string path =
      ::testing::TempDir() + "/replay_checkpoint_test.ckpt";
  TableOptions o = SmallOptions(20);
  o.prioritized = true;
  Table table(o);
  ChunkBuilder actor(5, 2, kStack, kSize);
  std::vector<proto::TransitionChunk> sent;
  for (int c = 0; c < 5; ++c) {
    sent.push_back(actor.MakeChunk(6, 7));
    ASSERT_TRUE(table.InsertChunk(sent.back()).ok());
  }
  proto::PriorityUpdate update;
  update.add_keys(25);
  update.add_priorities(7.5f);
  ASSERT_TRUE(table.UpdatePriorities(update).ok());
  ASSERT_TRUE(table.Sample(5).ok());
  ASSERT_TRUE(table.SaveCheckpoint(path).ok());

  Table restored(o);
  ASSERT_TRUE(restored.RestoreCheckpoint(path).ok());
  EXPECT_EQ(restored.size(), table.size());
  EXPECT_EQ(restored.oldest_key(), table.oldest_key());
  EXPECT_EQ(restored.num_frames(), table.num_frames());
  proto::ReplayStats a = table.Stats(), b = restored.Stats();
  EXPECT_EQ(a.inserts(), b.inserts());
  EXPECT_EQ(a.samples(), b.samples());
  EXPECT_EQ(a.evictions(), b.evictions());
  EXPECT_EQ(a.actors(0).next_sequence(), b.actors(0).next_sequence());
  // The restored table recognises a resent chunk as a duplicate.
  EXPECT_EQ(restored.InsertChunk(sent.back())->result(),
            proto::ChunkAck::DUPLICATE);
  // Samples of the restored table still decode to what was sent.
  auto batch = restored.Sample(50);
  ASSERT_TRUE(batch.ok());
  for (const auto& item : batch->items()) {
    const auto& t = sent[item.key() / 6].transitions(item.key() % 6);
    std::vector<uint8_t> obs;
    ASSERT_TRUE(transport::DecodeStack(*batch, item.obs_frame_indices(), kSize,
                                       kSize, &obs)
                    .ok());
    EXPECT_EQ(obs, ExpectedStack(t.obs_frame_ids()));
    if (item.key() == 25) {
      EXPECT_GT(item.probability(), 0.1);
    }
  }

  // Truncated and foreign files are DataLoss; the wrong stack size is a
  // precondition failure.
  {
    std::ifstream in(path, std::ios::binary);
    std::string bytes((std::istreambuf_iterator<char>(in)), {});
    std::ofstream out(path + ".cut", std::ios::binary);
    out << bytes.substr(0, bytes.size() / 2);
  }
  Table cut(o);
  EXPECT_EQ(cut.RestoreCheckpoint(path + ".cut").code(), StatusCode::kDataLoss);
  // One flipped bit anywhere is refused by the checksum before anything is
  // restored; bytes the records do not use are refused even under a valid
  // checksum; a format 2 file without its trailer is a truncated one; a
  // format 1 file (written before the trailer) still restores.
  std::string body;
  {
    std::ifstream in(path, std::ios::binary);
    std::string bytes((std::istreambuf_iterator<char>(in)), {});
    ASSERT_GT(bytes.size(), 100u);
    body = bytes.substr(0, bytes.size() - 12);
    std::string flipped = body;
    flipped[flipped.size() / 2] ^= 0x10;
    std::ofstream(path + ".flip", std::ios::binary)
        << flipped << bytes.substr(bytes.size() - 12);
    std::ofstream(path + ".junk", std::ios::binary)
        << SealCheckpointBody(body + "junk");
    std::ofstream(path + ".bare", std::ios::binary) << body;
    // Format 1: the header's first field (tag 0x08) says 1, no trailer.
    std::string v1 = body;
    const size_t at = v1.find(std::string("\x08\x02", 2), 8);
    ASSERT_LT(at, 12u);
    v1[at + 1] = 0x01;
    std::ofstream(path + ".v1", std::ios::binary) << v1;
  }
  Table flipped(o);
  const Status flip = flipped.RestoreCheckpoint(path + ".flip");
  EXPECT_EQ(flip.code(), StatusCode::kDataLoss);
  EXPECT_NE(flip.message().find("checksum mismatch"), std::string::npos)
      << flip;
  EXPECT_EQ(flipped.size(), 0u);
  Table junk(o);
  const Status extra = junk.RestoreCheckpoint(path + ".junk");
  EXPECT_EQ(extra.code(), StatusCode::kDataLoss);
  EXPECT_NE(extra.message().find("4 bytes after the last item"),
            std::string::npos)
      << extra;
  Table bare(o);
  const Status no_trailer = bare.RestoreCheckpoint(path + ".bare");
  EXPECT_NE(no_trailer.message().find("no checksum trailer"), std::string::npos)
      << no_trailer;
  Table v1(o);
  ASSERT_TRUE(v1.RestoreCheckpoint(path + ".v1").ok());
  EXPECT_EQ(v1.size(), table.size());
  for (const char* ext : {".flip", ".junk", ".bare", ".v1"}) {
    std::remove((path + ext).c_str());
  }
  TableOptions other = o;
  other.state.frame_stack = 4;
  Table wrong(other);
  EXPECT_EQ(wrong.RestoreCheckpoint(path).code(),
            StatusCode::kFailedPrecondition);
  Table missing(o);
  EXPECT_EQ(missing.RestoreCheckpoint(path + ".nope").code(),
            StatusCode::kNotFound);
  std::remove(path.c_str());
  std::remove((path + ".cut").c_str());
}

}  // namespace
}  // namespace xgdrl::replay
