#include "actor/n_step.h"

#include <gtest/gtest.h>

#include <vector>

namespace xgdrl::actor {
namespace {

// One-step transition t of an episode: s = [t], s' = [t + 1], reward r.
proto::Transition Step(uint32_t t, float r, bool terminal = false,
                       bool truncated = false, bool lap = false) {
  proto::Transition x;
  x.add_obs_frame_ids(t);
  x.add_next_obs_frame_ids(t + 1);
  x.set_action(t % 12);
  x.set_reward(r);
  x.set_terminal(terminal);
  x.set_truncated(truncated);
  x.set_lap_finished(lap);
  x.set_step(t);
  return x;
}

TEST(NStepTest, OneStepPassesTransitionsThroughUnchanged) {
  NStepAccumulator acc(1, 0.5);
  std::vector<proto::Transition> out;
  acc.Add(Step(0, 2.0f), &out);
  ASSERT_EQ(out.size(), 1u);
  EXPECT_EQ(out[0].SerializeAsString(), Step(0, 2.0f).SerializeAsString());
}

TEST(NStepTest, MidEpisodeTransitionsSpanNStepsWithDiscountedRewards) {
  NStepAccumulator acc(3, 0.5);
  std::vector<proto::Transition> out;
  acc.Add(Step(0, 1.0f), &out);
  acc.Add(Step(1, 2.0f), &out);
  EXPECT_TRUE(out.empty());  // step 0 needs steps 1 and 2
  acc.Add(Step(2, 4.0f), &out);
  acc.Add(Step(3, 8.0f), &out);
  ASSERT_EQ(out.size(), 2u);
  EXPECT_EQ(out[0].step(), 0u);
  EXPECT_EQ(out[0].obs_frame_ids(0), 0u);
  EXPECT_EQ(out[0].next_obs_frame_ids(0), 3u);  // s_3
  EXPECT_FLOAT_EQ(out[0].reward(), 1.0f + 0.5f * 2.0f + 0.25f * 4.0f);
  EXPECT_EQ(out[0].bootstrap_steps(), 3u);
  EXPECT_EQ(out[0].action(), 0u);  // the first step's action
  EXPECT_FLOAT_EQ(out[1].reward(), 2.0f + 0.5f * 4.0f + 0.25f * 8.0f);
  EXPECT_EQ(out[1].next_obs_frame_ids(0), 4u);
  EXPECT_FALSE(out[1].terminal() || out[1].truncated());
}

// The lap left travels like the frames: s's from the first step, s''s from
// the last one the window reaches.
TEST(NStepTest, TheLapLeftIsTakenAtBothEndsOfTheWindow) {
  NStepAccumulator acc(3, 0.5);
  std::vector<proto::Transition> out;
  for (uint32_t t = 0; t < 4; ++t) {
    proto::Transition x = Step(t, 1.0f, /*terminal=*/t == 3);
    x.set_lap_left(0.9f - 0.1f * t);
    x.set_next_lap_left(0.8f - 0.1f * t);
    acc.Add(x, &out);
  }
  ASSERT_EQ(out.size(), 4u);
  EXPECT_FLOAT_EQ(out[0].lap_left(), 0.9f);
  EXPECT_FLOAT_EQ(out[0].next_lap_left(), 0.6f);  // after step 2
  EXPECT_FLOAT_EQ(out[1].lap_left(), 0.8f);
  EXPECT_FLOAT_EQ(out[1].next_lap_left(), 0.5f);  // after step 3, the end
  EXPECT_FLOAT_EQ(out[3].lap_left(), 0.6f);
  EXPECT_FLOAT_EQ(out[3].next_lap_left(), 0.5f);
  // Steps without it give transitions without it.
  acc.Add(Step(0, 1.0f, true), &out);
  EXPECT_FALSE(out.back().has_lap_left() || out.back().has_next_lap_left());
}

// At every kind of episode end the pending steps flush with shorter
// windows that all reach the last state and carry its flags.
TEST(NStepTest, EpisodeEndsFlushWithTheLastStepsFlags) {
  for (int kind = 0; kind < 3; ++kind) {
    NStepAccumulator acc(3, 0.5);
    std::vector<proto::Transition> out;
    acc.Add(Step(0, 1.0f), &out);
    acc.Add(Step(1, 1.0f), &out);
    acc.Add(Step(2, 1.0f), &out);  // emits step 0
    acc.Add(Step(3, 10.0f, kind == 0, kind == 1, kind == 2), &out);
    ASSERT_EQ(out.size(), 4u) << kind;
    EXPECT_EQ(acc.pending(), 0u);
    // Step 0's window ended before the end: no flags.
    EXPECT_FALSE(out[0].terminal() || out[0].truncated() ||
                 out[0].lap_finished());
    const uint32_t spans[] = {3, 3, 2, 1};
    const float rewards[] = {1.75f, 1.0f + 0.5f + 2.5f, 1.0f + 5.0f, 10.0f};
    for (int i = 1; i < 4; ++i) {
      EXPECT_EQ(out[i].step(), static_cast<uint32_t>(i));
      EXPECT_EQ(out[i].bootstrap_steps(), spans[i]) << kind << " " << i;
      EXPECT_FLOAT_EQ(out[i].reward(), rewards[i]) << kind << " " << i;
      EXPECT_EQ(out[i].next_obs_frame_ids(0), 4u);  // the true last state
      EXPECT_EQ(out[i].terminal(), kind == 0);
      EXPECT_EQ(out[i].truncated(), kind == 1);
      EXPECT_EQ(out[i].lap_finished(), kind == 2);
    }
  }
}

TEST(NStepTest, AnEpisodeShorterThanNFlushesWhole) {
  NStepAccumulator acc(5, 1.0);
  std::vector<proto::Transition> out;
  acc.Add(Step(0, 1.0f), &out);
  acc.Add(Step(1, 2.0f, /*terminal=*/true), &out);
  ASSERT_EQ(out.size(), 2u);
  EXPECT_EQ(out[0].bootstrap_steps(), 2u);
  EXPECT_FLOAT_EQ(out[0].reward(), 3.0f);
  EXPECT_TRUE(out[0].terminal());
  // A new episode starts clean.
  out.clear();
  acc.Add(Step(10, 1.0f), &out);
  acc.Clear();
  EXPECT_EQ(acc.pending(), 0u);
}

}  // namespace
}  // namespace xgdrl::actor
