#include "env/car_racing_env.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "env/env_wrappers.h"
#include "tests/env/pure_pursuit.h"
#include "tests/env/test_tracks.h"

namespace xgdrl::env {
namespace {

std::unique_ptr<CarRacingEnv> MakeEnv(bool render = true) {
  EnvOptions options;
  options.render = render;
  options.frame_stack_depth = 3;
  StatusOr<std::unique_ptr<CarRacingEnv>> env = CarRacingEnv::Create(options);
  XG_CHECK(env.ok()) << env.status();
  return std::move(env).value();
}

Action Scripted(int i) {
  return {i % 40 < 20 ? 0.3f : -0.3f, i < 40 ? 0.6f : 0.2f, 0.0f};
}

std::vector<uint8_t> Stacked(const FrameStack& f) {
  std::vector<uint8_t> out(f.size());
  f.WriteUint8(out.data());
  return out;
}

TEST(CarRacingEnvTest, SameSeedSameImagesAndRewards) {
  auto a = MakeEnv(), b = MakeEnv();
  ASSERT_TRUE(a->Reset(3).ok());
  ASSERT_TRUE(b->Reset(3).ok());
  ASSERT_EQ(a->observation().size(), static_cast<size_t>(kStateBytes));
  EXPECT_EQ(a->observation(), b->observation());
  const std::vector<uint8_t> reset_frame = a->observation();
  for (int i = 0; i < 60; ++i) {
    StatusOr<StepResult> ra = a->Step(Scripted(i));
    StatusOr<StepResult> rb = b->Step(Scripted(i));
    ASSERT_TRUE(ra.ok() && rb.ok());
    ASSERT_EQ(ra->reward, rb->reward);
    ASSERT_EQ(a->observation(), b->observation()) << "step " << i;
  }
  EXPECT_NE(a->observation(), reset_frame);
  EXPECT_EQ(Stacked(a->frames()), Stacked(b->frames()));
}

TEST(CarRacingEnvTest, RenderingDoesNotChangeThePhysics) {
  auto drawn = MakeEnv(true), blind = MakeEnv(false);
  ASSERT_TRUE(drawn->Reset(8).ok());
  ASSERT_TRUE(blind->Reset(8).ok());
  EXPECT_TRUE(blind->observation().empty());
  for (int i = 0; i < 80; ++i) {
    StatusOr<StepResult> r1 = drawn->Step(Scripted(i));
    StatusOr<StepResult> r2 = blind->Step(Scripted(i));
    ASSERT_TRUE(r1.ok() && r2.ok());
    ASSERT_EQ(r1->reward, r2->reward);
    ASSERT_EQ(drawn->sim().hull_x(), blind->sim().hull_x());
  }
  EXPECT_TRUE(blind->observation().empty());
  EXPECT_EQ(blind->RenderLastStep().code(), StatusCode::kFailedPrecondition);
  EXPECT_EQ(blind->Step({2, 0, 0}).status().code(),
            StatusCode::kInvalidArgument);
}

TEST(FrameSkipEnvTest, SumsRewardsAndRendersOnlyTheLastFrame) {
  auto skipped = MakeEnv(), plain = MakeEnv();
  ASSERT_TRUE(skipped->Reset(5).ok());
  ASSERT_TRUE(plain->Reset(5).ok());
  FrameSkipEnv skip(skipped.get(), 3);
  std::vector<uint8_t> gray;
  FrameStack expected;
  ASSERT_TRUE(ToGray(plain->observation(), kStateWidth, kStateHeight,
                     GrayWeights::kPaper, &gray)
                  .ok());
  ASSERT_TRUE(expected.Reset(gray).ok());
  for (int k = 0; k < 20; ++k) {
    const Action a = Scripted(3 * k);
    StatusOr<SkipStepResult> s = skip.Step(a);
    ASSERT_TRUE(s.ok());
    EXPECT_EQ(s->env_steps, 3);
    double sum = 0;
    for (int i = 0; i < 3; ++i) sum += plain->Step(a)->reward;
    ASSERT_EQ(s->reward, sum);
    ASSERT_EQ(skipped->observation(), plain->observation());
    ASSERT_TRUE(ToGray(plain->observation(), kStateWidth, kStateHeight,
                       GrayWeights::kPaper, &gray)
                    .ok());
    ASSERT_TRUE(expected.Push(gray).ok());
  }
  // The stack saw one frame per agent step, not one per env step.
  EXPECT_EQ(Stacked(skipped->frames()), Stacked(expected));
}

TEST(FrameSkipEnvTest, StopsAtTheEpisodeEndAndRendersIt) {
  auto env = MakeEnv();
  env->Reset(CircleTrack(300));  // off the playfield at the first step
  const std::vector<uint8_t> reset_frame = env->observation();
  FrameSkipEnv skip(env.get(), 4);
  StatusOr<SkipStepResult> s = skip.Step({0, 0, 0});
  ASSERT_TRUE(s.ok());
  EXPECT_EQ(s->env_steps, 1);
  EXPECT_TRUE(s->terminated);
  EXPECT_EQ(s->reward, -100);
  EXPECT_TRUE(env->last_step_rendered());
  EXPECT_NE(env->observation(), reset_frame);  // the zoom moved on
}

TEST(PaperProtocolTest, FullGasBonusOnlyForGasOneBrakeZero) {
  auto a = MakeEnv(false), b = MakeEnv(false);
  ASSERT_TRUE(a->Reset(1).ok());
  ASSERT_TRUE(b->Reset(1).ok());
  PaperProtocol protocol(a.get());
  protocol.BeginEpisode();
  FrameSkipEnv reference(b.get(), 3);
  for (int k = 0; k < 30; ++k) {
    const Action act = k % 2 == 0 ? Action{0, 1, 0} : Action{0, 1, 0.2f};
    StatusOr<ProtocolStepResult> p = protocol.Step(act);
    StatusOr<SkipStepResult> r = reference.Step(act);
    ASSERT_TRUE(p.ok() && r.ok());
    EXPECT_EQ(p->raw_reward, r->reward);
    EXPECT_EQ(p->reward, k % 2 == 0 ? 1.5 * r->reward : r->reward) << k;
  }
}

TEST(PaperProtocolTest, EndsWhenTheShapedTotalGoesNegative) {
  auto env = MakeEnv(false);
  ASSERT_TRUE(env->Reset(0).ok());
  PaperProtocol protocol(env.get());
  protocol.BeginEpisode();
  // Standing still: +2000/N - 0.3 first, then -0.3 per agent step.
  int steps = 0;
  StatusOr<ProtocolStepResult> p = ProtocolStepResult{};
  do {
    p = protocol.Step({0, 0, 1});
    ASSERT_TRUE(p.ok());
    ++steps;
  } while (!p->done());
  EXPECT_TRUE(p->early_stop);
  EXPECT_FALSE(p->terminated);
  EXPECT_LT(protocol.shaped_total(), 0);
  EXPECT_EQ(steps, 21);  // 2000/319 - 0.3 * k < 0 first at k = 21
  EXPECT_EQ(protocol.Step({0, 0, 1}).status().code(),
            StatusCode::kFailedPrecondition);
  protocol.BeginEpisode();
  EXPECT_TRUE(protocol.Step({0, 0, 1}).ok());  // env episode still running
}

TEST(PaperProtocolTest, EndsAfterConsecutiveNegativesPastTheGrace) {
  auto env = MakeEnv(false);
  ASSERT_TRUE(env->Reset(0).ok());
  ProtocolOptions options;
  options.negative_grace_steps = 2;
  options.negative_patience = 5;
  PaperProtocol protocol(env.get(), options);
  protocol.BeginEpisode();
  StatusOr<ProtocolStepResult> p = ProtocolStepResult{};
  do {
    p = protocol.Step({0, 0, 1});
    ASSERT_TRUE(p.ok());
  } while (!p->done());
  EXPECT_TRUE(p->early_stop);
  EXPECT_EQ(protocol.agent_steps(), 7);  // negatives counted at steps 3..7
  EXPECT_GT(protocol.shaped_total(), 0);
}

TEST(PaperProtocolTest, RulesSwitchOffAndTheFrameLimitCuts) {
  auto env = MakeEnv(false);
  ASSERT_TRUE(env->Reset(0).ok());
  ProtocolOptions options;
  options.negative_patience = 0;  // off
  options.end_on_negative_return = false;
  options.max_env_frames = 100;
  PaperProtocol protocol(env.get(), options);
  protocol.BeginEpisode();
  // Standing still goes negative at agent step 21 (see above); only the
  // frame limit ends it: 34 agent steps of 3 frames reach 100 frames.
  StatusOr<ProtocolStepResult> p = ProtocolStepResult{};
  do {
    p = protocol.Step({0, 0, 1});
    ASSERT_TRUE(p.ok());
    EXPECT_EQ(p->env_steps, 3);
  } while (!p->done());
  EXPECT_TRUE(p->early_stop);
  EXPECT_FALSE(p->terminated || p->truncated);
  EXPECT_EQ(protocol.agent_steps(), 34);
  EXPECT_EQ(protocol.env_frames(), 102);
  EXPECT_LT(protocol.shaped_total(), 0);
}

// visited(i) over a string: '1' visited, anything else not.
struct VisitedString {
  std::string tiles;
  bool operator()(int i) const { return tiles.at(i) == '1'; }
};

TEST(TileSkipCounterTest, ChargesEachTileLeftBehindOnce) {
  TileSkipCounter c(/*window=*/2, /*max_jump=*/20);
  c.Reset();
  //                 0123456789
  VisitedString v{"1100000000"};
  EXPECT_EQ(c.Update(10, v), 0);
  v.tiles = "1111100000";  // reached 4: judges 2 (visited)
  EXPECT_EQ(c.Update(10, v), 0);
  EXPECT_EQ(c.furthest(), 4);
  v.tiles = "1111101100";  // skipped 5, reached 7: judges 3..5
  EXPECT_EQ(c.Update(10, v), 1);
  EXPECT_EQ(c.Update(10, v), 0);  // not charged twice
  v.tiles = "1111111100";         // going back for 5 refunds nothing
  EXPECT_EQ(c.Update(10, v), 0);
  c.Reset();
  EXPECT_EQ(c.furthest(), 1);
  EXPECT_EQ(c.Update(10, VisitedString{"1100000110"}), 5);  // 2..6
}

TEST(TileSkipCounterTest, DoesNotFollowJumpsAndNeverJudgesTheLastTiles) {
  TileSkipCounter c(/*window=*/2, /*max_jump=*/3);
  c.Reset();
  // A car that crossed to tile 8 (beyond the jump) is not followed.
  EXPECT_EQ(c.Update(10, VisitedString{"1100000010"}), 0);
  EXPECT_EQ(c.furthest(), 1);
  // Spinning onto the tile behind the start (9) is not a lap either.
  EXPECT_EQ(c.Update(10, VisitedString{"1100000001"}), 0);
  // Every tile but 8 and 9, the last `window`: nothing is judged past 7.
  EXPECT_EQ(c.Update(10, VisitedString{"1111111100"}), 0);
  EXPECT_EQ(c.furthest(), 7);  // 1 -> 4 -> 7: followed as far as it chains
  EXPECT_EQ(c.Update(10, VisitedString{"1111111100"}), 0);
  EXPECT_EQ(c.furthest(), 7);
}

TEST(LapLeftFractionTest, CountsToTheLastTileOrRoundToTheFurthestLeftBehind) {
  // 10 tiles, window 2. At reset (0 and 1 visited): 8 tiles to go.
  EXPECT_FLOAT_EQ(LapLeftFraction(10, VisitedString{"1100000000"}, 2, 20),
                  0.8f);
  // Reached 6 in order: 3 to go.
  EXPECT_FLOAT_EQ(LapLeftFraction(10, VisitedString{"1111111000"}, 2, 20),
                  0.3f);
  // Reached 6 with 5 unvisited: within the window, still ahead.
  EXPECT_FLOAT_EQ(LapLeftFraction(10, VisitedString{"1111101000"}, 2, 20),
                  0.3f);
  // Reached 7 with 3 and 4 left behind: round the start (3 tiles), on to 4.
  EXPECT_FLOAT_EQ(LapLeftFraction(10, VisitedString{"1110011100"}, 2, 20),
                  0.7f);
  // Every tile but the last: one to go.
  EXPECT_FLOAT_EQ(LapLeftFraction(10, VisitedString{"1111111110"}, 2, 20),
                  0.1f);
  EXPECT_FLOAT_EQ(LapLeftFraction(0, VisitedString{""}, 2, 20), 0.0f);
}

// Drives seed 0 with `drive`, one frame per agent step, to the episode's
// end and returns the steps; `skipped` gets the protocol's count, `lap`
// whether the episode ended with a lap.
template <typename Drive>
std::vector<ProtocolStepResult> Episode(double penalty, int max_charge,
                                        Drive drive, int* skipped, bool* lap) {
  auto env = MakeEnv(false);
  XG_CHECK(env->Reset(0).ok());
  ProtocolOptions options;
  options.negative_patience = 0;
  options.end_on_negative_return = false;
  options.skipped_tile_penalty = penalty;
  options.skipped_tile_max_charge = max_charge;
  options.repeat = 1;  // the pure-pursuit driver steers every frame
  PaperProtocol protocol(env.get(), options);
  protocol.BeginEpisode();
  std::vector<ProtocolStepResult> steps;
  *lap = false;
  for (int i = 0; i < kMaxEpisodeSteps; ++i) {
    StatusOr<ProtocolStepResult> p = protocol.Step(drive(env->sim()));
    XG_CHECK(p.ok());
    steps.push_back(*p);
    if (p->done()) {
      *lap = p->lap_finished;
      break;
    }
  }
  *skipped = protocol.tiles_skipped();
  return steps;
}

// Pure pursuit on seed 0's track, aiming `lookahead` more tiles ahead.
std::function<Action(const CarRacingSim&)> Driver(int lookahead) {
  auto env = MakeEnv(false);
  XG_CHECK(env->Reset(0).ok());
  auto driver =
      std::make_shared<PurePursuit>(env->sim().track(), 90, lookahead);
  auto track = env->sim().shared_track();  // keeps the track alive
  return [driver, track](const CarRacingSim& sim) {
    return driver->Act(sim.hull_x(), sim.hull_y(), sim.hull_angle(),
                       sim.speed());
  };
}

std::vector<double> Rewards(const std::vector<ProtocolStepResult>& steps) {
  std::vector<double> out;
  for (const ProtocolStepResult& s : steps) out.push_back(s.reward);
  return out;
}

TEST(PaperProtocolTest, ACleanLapPaysNoSkippedTilePenalty) {
  int skipped_off = -1, skipped_on = -1;
  bool lap_off = false, lap_on = false;
  const auto off = Episode(0, 5, Driver(0), &skipped_off, &lap_off);
  const auto on = Episode(20, 5, Driver(0), &skipped_on, &lap_on);
  EXPECT_TRUE(lap_on);
  EXPECT_EQ(skipped_on, 0);
  EXPECT_EQ(Rewards(on), Rewards(off));
}

TEST(PaperProtocolTest, ChargesThePenaltyForEachTileLeftBehind) {
  // Aiming 4 tiles further ahead cuts the corners over the grass (seed 0:
  // 49 tiles left behind).
  int skipped_off = -1, skipped_on = -1;
  bool lap_off = false, lap_on = false;
  const auto off = Episode(0, 5, Driver(4), &skipped_off, &lap_off);
  const auto on = Episode(20, 5, Driver(4), &skipped_on, &lap_on);
  EXPECT_FALSE(lap_on);       // tiles were missed, so the lap never ends
  EXPECT_EQ(skipped_off, 0);  // not counted when off
  EXPECT_GT(skipped_on, 10);
  ASSERT_EQ(on.size(), off.size());
  int counted = 0;
  for (size_t i = 0; i < on.size(); ++i) {
    counted += on[i].tiles_skipped;
    EXPECT_NEAR(off[i].reward - on[i].reward,
                20.0 * std::min(on[i].tiles_skipped, 5), 1e-9);
  }
  EXPECT_EQ(counted, skipped_on);
}

TEST(LapLeftFractionTest, ShrinksOnACleanLapAndJumpsUpAtASkip) {
  for (int lookahead : {0, 4}) {  // 4 cuts corners (49 tiles left behind)
    auto env = MakeEnv(false);
    ASSERT_TRUE(env->Reset(0).ok());
    const int n = env->sim().tiles_total();
    EXPECT_FLOAT_EQ(LapLeftFraction(env->sim()),
                    static_cast<float>(n - 2) / static_cast<float>(n));
    auto drive = Driver(lookahead);
    float previous = LapLeftFraction(env->sim());
    int rises = 0;
    for (int i = 0; i < kMaxEpisodeSteps; ++i) {
      StatusOr<StepResult> r = env->Step(drive(env->sim()), false);
      ASSERT_TRUE(r.ok());
      const float now = LapLeftFraction(env->sim());
      ASSERT_GE(now, 0.0f);
      ASSERT_LT(now, 1.0f);
      const bool rose = now > previous;
      // It rises only when a tile falls behind.
      if (rose) {
        ++rises;
        EXPECT_GT(TilesLeftBehind(env->sim()), 0) << "step " << i;
      }
      previous = now;
      if (r->done()) break;
    }
    if (lookahead == 0) {
      EXPECT_EQ(rises, 0);
    } else {
      EXPECT_GT(rises, 0);
    }
  }
}

TEST(TilesLeftBehindTest, MatchesTheCounterThatWatchedTheEpisode) {
  auto env = MakeEnv(false);
  ASSERT_TRUE(env->Reset(0).ok());
  EXPECT_EQ(TilesLeftBehind(env->sim()), 0);
  ProtocolOptions options;
  options.negative_patience = 0;
  options.end_on_negative_return = false;
  options.skipped_tile_penalty = 1;
  options.skipped_tile_window = kTilesBehindWindow;
  options.skipped_tile_max_jump = kTilesBehindMaxJump;
  options.repeat = 1;
  PaperProtocol protocol(env.get(), options);
  protocol.BeginEpisode();
  auto drive = Driver(4);  // cuts corners: seed 0 leaves 49 tiles behind
  int checked = 0;
  for (int i = 0; i < kMaxEpisodeSteps; ++i) {
    StatusOr<ProtocolStepResult> p = protocol.Step(drive(env->sim()));
    ASSERT_TRUE(p.ok());
    if (i % 50 == 0 || p->done()) {
      EXPECT_EQ(TilesLeftBehind(env->sim()), protocol.tiles_skipped())
          << "step " << i;
      ++checked;
    }
    if (p->done()) break;
  }
  EXPECT_GT(protocol.tiles_skipped(), 10);
  EXPECT_GT(checked, 10);
}

TEST(PaperProtocolTest, OneStepChargesAtMostTheCap) {
  // Frame-skip-free steps leave few tiles at once; a cap of 1 shows it.
  int skipped = -1;
  bool lap = false;
  const auto off = Episode(0, 1, Driver(8), &skipped, &lap);
  const auto on = Episode(20, 1, Driver(8), &skipped, &lap);
  ASSERT_EQ(on.size(), off.size());
  int more_than_one = 0;
  for (size_t i = 0; i < on.size(); ++i) {
    if (on[i].tiles_skipped > 1) ++more_than_one;
    EXPECT_NEAR(off[i].reward - on[i].reward,
                on[i].tiles_skipped > 0 ? 20.0 : 0.0, 1e-9);
  }
  EXPECT_GT(more_than_one, 0);
}

TEST(CarRacingEnvTest, RestoreGivesTheSameImagesAgain) {
  auto env = MakeEnv();
  ASSERT_TRUE(env->Reset(6).ok());
  for (int i = 0; i < 70; ++i) ASSERT_TRUE(env->Step(Scripted(i)).ok());
  const EnvSnapshot snap = env->Snapshot();
  std::vector<std::vector<uint8_t>> obs, stacks;
  for (int i = 70; i < 100; ++i) {
    ASSERT_TRUE(env->Step(Scripted(i)).ok());
    obs.push_back(env->observation());
    stacks.push_back(Stacked(env->frames()));
  }
  for (int round = 0; round < 2; ++round) {
    ASSERT_TRUE(env->Restore(snap).ok());
    EXPECT_EQ(env->observation(), snap.observation);
    for (int i = 70; i < 100; ++i) {
      ASSERT_TRUE(env->Step(Scripted(i)).ok());
      ASSERT_EQ(env->observation(), obs[i - 70]) << i;
      ASSERT_EQ(Stacked(env->frames()), stacks[i - 70]) << i;
    }
  }
}

TEST(CarRacingEnvTest, HumanViewHasTheRightSize) {
  auto env = MakeEnv(false);
  std::vector<uint8_t> rgb;
  EXPECT_EQ(env->RenderHuman(&rgb).code(), StatusCode::kFailedPrecondition);
  ASSERT_TRUE(env->Reset(0).ok());
  ASSERT_TRUE(env->RenderHuman(&rgb).ok());
  EXPECT_EQ(rgb.size(), static_cast<size_t>(kHumanBytes));
}

}  // namespace
}  // namespace xgdrl::env
