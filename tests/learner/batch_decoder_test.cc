#include "learner/batch_decoder.h"

#include <gtest/gtest.h>

#include <vector>

#include "learner/async_decoder.h"
#include "transport/frame_codec.h"

namespace xgdrl::learner {
namespace {

constexpr uint32_t kSize = 8;

// States of 2 frames of size x size, 12 actions.
StateSpec Spec(uint32_t size) {
  StateSpec spec;
  spec.frame_stack = 2;
  spec.frame_size = static_cast<int>(size);
  spec.num_actions = 12;
  return spec;
}

std::vector<uint8_t> Pixels(int seed) {
  std::vector<uint8_t> p(kSize * kSize);
  for (size_t i = 0; i < p.size(); ++i)
    p[i] = static_cast<uint8_t>(seed * 31 + i);
  return p;
}

// Frames 0..3 (PNG and raw mixed); two items with stacks of 2.
proto::SampleBatch MakeBatch() {
  proto::SampleBatch batch;
  for (int f = 0; f < 4; ++f) {
    const auto px = Pixels(f);
    EXPECT_TRUE(transport::EncodeGrayFrame(
                    px.data(), kSize, kSize,
                    f % 2 ? proto::FRAME_RAW_GRAY8 : proto::FRAME_PNG_GRAY8, 3,
                    batch.add_frames())
                    .ok());
  }
  const uint32_t obs[2][2] = {{0, 1}, {2, 2}};
  const uint32_t next[2][2] = {{1, 2}, {2, 3}};
  for (int i = 0; i < 2; ++i) {
    proto::SampledItem* item = batch.add_items();
    item->set_key(100 + i);
    item->add_obs_frame_indices(obs[i][0]);
    item->add_obs_frame_indices(obs[i][1]);
    item->add_next_obs_frame_indices(next[i][0]);
    item->add_next_obs_frame_indices(next[i][1]);
    item->set_action(i + 1);
    item->set_reward(0.5f * i);
    item->set_terminal(i == 1);
    item->set_truncated(false);
    item->set_lap_finished(i == 1);
    item->set_importance_weight(0.25f + i);
  }
  batch.set_table_size(42);
  return batch;
}

void ExpectFrame(const uint8_t* got, int frame) {
  const auto px = Pixels(frame);
  for (size_t i = 0; i < px.size(); ++i) {
    ASSERT_EQ(got[i], px[i]) << "frame " << frame << " px " << i;
  }
}

TEST(BatchDecoderTest, RebuildsStacksAndScalars) {
  for (int threads : {1, 2}) {
    nn::ThreadPool pool(threads);
    BatchDecoder decoder(Spec(kSize), &pool);
    DecodedBatch out;
    ASSERT_TRUE(decoder.Decode(MakeBatch(), &out).ok());
    const int64_t f = kSize * kSize;
    ExpectFrame(out.states.data() + 0 * f, 0);
    ExpectFrame(out.states.data() + 1 * f, 1);
    ExpectFrame(out.states.data() + 2 * f, 2);
    ExpectFrame(out.states.data() + 3 * f, 2);
    ExpectFrame(out.next_states.data() + 0 * f, 1);
    ExpectFrame(out.next_states.data() + 1 * f, 2);
    ExpectFrame(out.next_states.data() + 3 * f, 3);
    EXPECT_EQ(out.scalars.keys, (std::vector<uint64_t>{100, 101}));
    EXPECT_EQ(out.scalars.actions, (std::vector<int32_t>{1, 2}));
    EXPECT_EQ(out.scalars.terminal, (std::vector<uint8_t>{0, 1}));
    EXPECT_EQ(out.scalars.lap_finished, (std::vector<uint8_t>{0, 1}));
    EXPECT_FLOAT_EQ(out.scalars.importance_weights[1], 1.25f);
    EXPECT_EQ(out.table_size, 42u);
    EXPECT_EQ(out.distinct_frames, 4);
    // Absent lap fractions decode as -1 (the learner refuses them when
    // learner.success_p.lap_input needs them).
    EXPECT_EQ(out.scalars.lap_left, (std::vector<float>{-1.0f, -1.0f}));
  }
  proto::SampleBatch with_lap = MakeBatch();
  with_lap.mutable_items(1)->set_lap_left(0.25f);
  with_lap.mutable_items(1)->set_next_lap_left(0.0f);
  DecodedBatch out;
  ASSERT_TRUE(BatchDecoder(Spec(kSize)).Decode(with_lap, &out).ok());
  EXPECT_EQ(out.scalars.lap_left, (std::vector<float>{-1.0f, 0.25f}));
  EXPECT_EQ(out.scalars.next_lap_left, (std::vector<float>{-1.0f, 0.0f}));
}

TEST(BatchDecoderTest, CachesFramesByHandleAndChecksTheirBytes) {
  BatchDecoder decoder(Spec(kSize), nullptr, 4);
  DecodedBatch out;
  proto::SampleBatch batch = MakeBatch();
  for (int f = 0; f < 4; ++f) batch.mutable_frames(f)->set_frame_id(10 + f);
  ASSERT_TRUE(decoder.Decode(batch, &out).ok());
  EXPECT_EQ(decoder.cache_misses(), 4u);
  ASSERT_TRUE(decoder.Decode(batch, &out).ok());
  EXPECT_EQ(decoder.cache_hits(), 4u);
  EXPECT_EQ(decoder.cache_misses(), 4u);
  // Handle 12 now names other pixels (a restarted replay): decoded afresh.
  const auto px = Pixels(7);
  ASSERT_TRUE(transport::EncodeGrayFrame(px.data(), kSize, kSize,
                                         proto::FRAME_PNG_GRAY8, 3,
                                         batch.mutable_frames(2))
                  .ok());
  ASSERT_TRUE(decoder.Decode(batch, &out).ok());
  EXPECT_EQ(decoder.cache_misses(), 5u);
  ExpectFrame(out.states.data() + 2 * kSize * kSize, 7);
  ExpectFrame(out.next_states.data() + 1 * kSize * kSize, 7);
  ExpectFrame(out.states.data() + 0 * kSize * kSize, 0);
  // A batch with new handles evicts (cache of 4 grown to 8) and stays right.
  proto::SampleBatch other = MakeBatch();
  for (int f = 0; f < 4; ++f) other.mutable_frames(f)->set_frame_id(20 + f);
  for (int round = 0; round < 3; ++round) {
    ASSERT_TRUE(decoder.Decode(round % 2 ? batch : other, &out).ok());
    ExpectFrame(out.states.data() + 2 * kSize * kSize, round % 2 ? 7 : 2);
  }
}

TEST(BatchDecoderTest, RejectsWhatDoesNotFit) {
  BatchDecoder decoder(Spec(kSize));
  DecodedBatch out;
  proto::SampleBatch bad = MakeBatch();
  bad.mutable_items(0)->set_obs_frame_indices(1, 9);
  EXPECT_EQ(decoder.Decode(bad, &out).code(), StatusCode::kInvalidArgument);
  bad = MakeBatch();
  bad.mutable_items(1)->set_action(12);
  EXPECT_EQ(decoder.Decode(bad, &out).code(), StatusCode::kInvalidArgument);
  bad = MakeBatch();
  bad.mutable_items(1)->add_next_obs_frame_indices(0);  // stack of 3
  EXPECT_EQ(decoder.Decode(bad, &out).code(), StatusCode::kInvalidArgument);
  bad = MakeBatch();
  bad.mutable_items(0)->set_lap_left(1.01f);
  EXPECT_EQ(decoder.Decode(bad, &out).code(), StatusCode::kInvalidArgument);
  bad = MakeBatch();
  bad.mutable_frames(2)->set_data("not a png");
  EXPECT_EQ(decoder.Decode(bad, &out).code(), StatusCode::kInvalidArgument);
  BatchDecoder wrong_size(Spec(kSize * 2));
  EXPECT_EQ(wrong_size.Decode(MakeBatch(), &out).code(),
            StatusCode::kInvalidArgument);
  EXPECT_EQ(decoder.Decode(proto::SampleBatch(), &out).code(),
            StatusCode::kInvalidArgument);
}

// A sequence of batches (new handles, changed pixels, a bad one) through the
// AsyncDecoder and a BatchDecoder gives the same outputs and statuses, and
// a finished batch stays intact while the next one decodes.
TEST(AsyncDecoderTest, DecodesAsABatchDecoderDoesWhileTheLastBatchStaysValid) {
  std::vector<proto::SampleBatch> batches;
  for (int b = 0; b < 6; ++b) {
    proto::SampleBatch batch = MakeBatch();
    for (int f = 0; f < 4; ++f) {
      batch.mutable_frames(f)->set_frame_id(10 * (b % 3) + f);
      if (b == 4 && f == 1) {  // a handle reused for other pixels
        const auto px = Pixels(9);
        EXPECT_TRUE(transport::EncodeGrayFrame(px.data(), kSize, kSize,
                                               proto::FRAME_PNG_GRAY8, 3,
                                               batch.mutable_frames(f))
                        .ok());
        batch.mutable_frames(f)->set_frame_id(10 * (b % 3) + f);
      }
    }
    batch.set_table_size(100 + b);
    batches.push_back(batch);
  }
  batches[3].mutable_items(1)->set_action(12);  // refused

  BatchDecoder reference(Spec(kSize), nullptr, 4);
  AsyncDecoder async(Spec(kSize), 4);
  async.Start(batches[0]);
  StatusOr<const DecodedBatch*> current = async.Finish();
  for (size_t b = 0; b < batches.size(); ++b) {
    DecodedBatch expected;
    const Status want = reference.Decode(batches[b], &expected);
    ASSERT_EQ(current.status().code(), want.code()) << "batch " << b;
    // Snapshot the finished batch, decode the next one, compare both.
    DecodedBatch kept;
    if (current.ok()) kept = **current;
    if (b + 1 < batches.size()) async.Start(batches[b + 1]);
    if (current.ok()) {
      const DecodedBatch& got = **current;
      EXPECT_EQ(got.states, expected.states) << "batch " << b;
      EXPECT_EQ(got.next_states, expected.next_states) << "batch " << b;
      EXPECT_EQ(got.scalars.keys, expected.scalars.keys);
      EXPECT_EQ(got.scalars.actions, expected.scalars.actions);
      EXPECT_EQ(got.table_size, 100u + b);
    }
    if (b + 1 == batches.size()) break;
    StatusOr<const DecodedBatch*> next = async.Finish();
    if (current.ok()) {  // still intact after the next decode
      EXPECT_EQ((*current)->states, kept.states) << "batch " << b;
      EXPECT_EQ((*current)->table_size, kept.table_size);
    }
    current = next;
  }
  EXPECT_EQ(async.cache_hits(), reference.cache_hits());
  EXPECT_EQ(async.cache_misses(), reference.cache_misses());
}

}  // namespace
}  // namespace xgdrl::learner
