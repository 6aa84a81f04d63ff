#include "env/car_racing_sim.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "common/seed.h"
#include "tests/env/pure_pursuit.h"
#include "tests/env/test_tracks.h"

namespace xgdrl::env {
namespace {

// A deterministic random policy (seeded, never the clock).
class RandomPolicy {
 public:
  explicit RandomPolicy(uint64_t seed) : rng_(seed) {}
  Action Next() {
    std::uniform_real_distribution<float> steer(-1, 1), unit(0, 1);
    return {steer(rng_), unit(rng_), unit(rng_) * 0.3f};
  }

 private:
  std::mt19937_64 rng_;
};

TEST(CarRacingSimTest, ResetBanksTilesZeroAndOne) {
  CarRacingSim sim;
  ASSERT_TRUE(sim.Reset(0).ok());
  EXPECT_EQ(sim.tiles_total(), 319);
  EXPECT_EQ(sim.tiles_visited(), 2);
  EXPECT_DOUBLE_EQ(sim.t(), 0.02);
  EXPECT_EQ(sim.steps(), 0);
  EXPECT_EQ(sim.wheel_tiles(0), std::vector<int>{1});
  EXPECT_EQ(sim.wheel_tiles(1), std::vector<int>{1});
  EXPECT_EQ(sim.wheel_tiles(2), std::vector<int>{0});
  EXPECT_EQ(sim.wheel_tiles(3), std::vector<int>{0});
  EXPECT_NEAR(sim.hull_x(), 220.385, 0.01);
  EXPECT_NEAR(sim.hull_y(), -52.164, 0.01);
  // The first step returns the banked 2000/N minus the step cost.
  StatusOr<StepResult> r = sim.Step({0, 0, 0});
  ASSERT_TRUE(r.ok());
  EXPECT_NEAR(r->reward, 2000.0 / 319 - 0.1, 1e-12);
  EXPECT_FALSE(r->done());
  for (int i = 0; i < 20; ++i) {
    r = sim.Step({0, 0, 0});
    ASSERT_TRUE(r.ok());
    EXPECT_NEAR(r->reward, -0.1, 1e-12);
  }
  EXPECT_EQ(sim.steps(), 21);
  EXPECT_NEAR(sim.total_reward(), 2000.0 / 319 - 2.1, 1e-9);
}

TEST(CarRacingSimTest, EachNewTilePaysThousandOverN) {
  CarRacingSim sim;
  ASSERT_TRUE(sim.Reset(0).ok());
  const double per_tile = 1000.0 / sim.tiles_total();
  int visited = sim.tiles_visited();
  int gained = 0;
  (void)sim.Step({0, 0, 0});
  for (int i = 0; i < 150; ++i) {
    StatusOr<StepResult> r = sim.Step({0, 0.6f, 0});
    ASSERT_TRUE(r.ok());
    const int now = sim.tiles_visited();
    EXPECT_NEAR(r->reward, -0.1 + (now - visited) * per_tile, 1e-9);
    gained += now - visited;
    visited = now;
  }
  EXPECT_GT(gained, 10);
}

TEST(CarRacingSimTest, VisitedTilesAreRepaintedRoadColour) {
  CarRacingSim sim;
  ASSERT_TRUE(sim.Reset(0).ok());
  std::vector<int> tile_to_quad;
  sim.track().RoadQuads(&tile_to_quad);
  const Scene& before = sim.scene();
  EXPECT_EQ((*before.road)[tile_to_quad[8]].color, (Rgb{107, 107, 107}));
  for (int i = 0; i < 100; ++i) ASSERT_TRUE(sim.Step({0, 0.6f, 0}).ok());
  ASSERT_GT(sim.tiles_visited(), 9);
  const Scene& after = sim.scene();
  EXPECT_EQ((*after.road)[tile_to_quad[8]].color, kRoadColor);
  // A tile the car has not reached keeps its stripe shade (199 % 3 == 1).
  EXPECT_EQ((*after.road)[tile_to_quad[199]].color, (Rgb{104, 104, 104}));
  EXPECT_GT(after.t, 2.0);
}

// car_racing.md 10: Gymnasium shows the score "0045" at step 80 of seed 0
// with gas 0.5 for 60 steps, then coasting. The frame is drawn before the
// step's -0.1, so the scene carries the total from before it.
TEST(CarRacingSimTest, ScoreAtStepEightyMatchesGymnasium) {
  CarRacingSim sim;
  ASSERT_TRUE(sim.Reset(0).ok());
  for (int i = 0; i < 80; ++i) {
    ASSERT_TRUE(sim.Step({0, i < 60 ? 0.5f : 0.0f, 0}).ok());
  }
  EXPECT_EQ(static_cast<int>(sim.scene().total_reward), 45);
  EXPECT_NEAR(sim.scene().total_reward, sim.total_reward() + 0.1, 1e-9);
}

TEST(CarRacingSimTest, SameSeedSameActionsSameEverything) {
  CarRacingSim a, b;
  ASSERT_TRUE(a.Reset(11).ok());
  ASSERT_TRUE(b.Reset(11).ok());
  RandomPolicy pa(DeriveSeed(1, {2})), pb(DeriveSeed(1, {2}));
  for (int i = 0; i < 300; ++i) {
    StatusOr<StepResult> ra = a.Step(pa.Next());
    StatusOr<StepResult> rb = b.Step(pb.Next());
    ASSERT_TRUE(ra.ok() && rb.ok());
    ASSERT_EQ(ra->reward, rb->reward) << i;
    ASSERT_EQ(ra->terminated, rb->terminated);
    ASSERT_EQ(a.hull_x(), b.hull_x()) << i;
    ASSERT_EQ(a.hull_y(), b.hull_y()) << i;
    ASSERT_EQ(a.hull_angle(), b.hull_angle()) << i;
    if (ra->done()) break;
  }
}

TEST(CarRacingSimTest, LeavingThePlayfieldTerminatesWithMinus100) {
  CarRacingSim sim;
  sim.Reset(CircleTrack(300));  // starts at x = 340 > 333.33
  StatusOr<StepResult> r = sim.Step({0, 0, 0});
  ASSERT_TRUE(r.ok());
  EXPECT_TRUE(r->terminated);
  EXPECT_FALSE(r->truncated);
  EXPECT_FALSE(r->lap_finished);
  EXPECT_EQ(r->reward, -100);
  EXPECT_EQ(sim.total_reward(), -100);
  EXPECT_EQ(sim.Step({0, 0, 0}).status().code(),
            StatusCode::kFailedPrecondition);
  // Inside the playfield the same circle is an ordinary track.
  sim.Reset(CircleTrack(200));
  r = sim.Step({0, 0, 0});
  ASSERT_TRUE(r.ok());
  EXPECT_FALSE(r->terminated);
}

TEST(CarRacingSimTest, PurePursuitFinishesALap) {
  CarRacingSim sim;
  ASSERT_TRUE(sim.Reset(0).ok());
  PurePursuit driver(sim.track());
  StepResult r;
  while (!r.done()) {
    StatusOr<StepResult> s = sim.Step(
        driver.Act(sim.hull_x(), sim.hull_y(), sim.hull_angle(), sim.speed()));
    ASSERT_TRUE(s.ok()) << s.status();
    r = *s;
  }
  EXPECT_TRUE(r.terminated);
  EXPECT_TRUE(r.lap_finished);
  EXPECT_FALSE(r.truncated);
  EXPECT_LT(sim.steps(), kMaxEpisodeSteps);
  EXPECT_EQ(sim.tiles_visited(), sim.tiles_total());
  // A full lap is worth 1000 - 0.1 * T.
  EXPECT_NEAR(sim.total_reward(), 1000 - 0.1 * sim.steps(), 1e-6);
}

TEST(CarRacingSimTest, TruncatesAtThousandSteps) {
  CarRacingSim sim;
  ASSERT_TRUE(sim.Reset(2).ok());
  StatusOr<StepResult> r = sim.Step({0, 0, 0});
  for (int i = 1; i < kMaxEpisodeSteps; ++i) {
    ASSERT_TRUE(r.ok());
    ASSERT_FALSE(r->done()) << i;
    r = sim.Step({0, 0, 0});
  }
  ASSERT_TRUE(r.ok());
  EXPECT_TRUE(r->truncated);
  EXPECT_FALSE(r->terminated);
  EXPECT_EQ(sim.steps(), kMaxEpisodeSteps);
  EXPECT_EQ(sim.Step({0, 0, 0}).status().code(),
            StatusCode::kFailedPrecondition);
}

struct Trace {
  std::vector<StepResult> results;
  std::vector<double> xs, ys, angles;
};

Trace RunActions(CarRacingSim* sim, const std::vector<Action>& actions) {
  Trace t;
  for (const Action& a : actions) {
    StatusOr<StepResult> r = sim->Step(a);
    XG_CHECK(r.ok()) << r.status();
    t.results.push_back(*r);
    t.xs.push_back(sim->hull_x());
    t.ys.push_back(sim->hull_y());
    t.angles.push_back(sim->hull_angle());
    if (r->done()) break;
  }
  return t;
}

void ExpectSame(const Trace& a, const Trace& b) {
  ASSERT_EQ(a.results.size(), b.results.size());
  for (size_t i = 0; i < a.results.size(); ++i) {
    ASSERT_EQ(a.results[i].reward, b.results[i].reward) << i;
    ASSERT_EQ(a.results[i].terminated, b.results[i].terminated) << i;
    ASSERT_EQ(a.results[i].truncated, b.results[i].truncated) << i;
    ASSERT_EQ(a.results[i].lap_finished, b.results[i].lap_finished) << i;
    ASSERT_EQ(a.xs[i], b.xs[i]) << i;
    ASSERT_EQ(a.ys[i], b.ys[i]) << i;
    ASSERT_EQ(a.angles[i], b.angles[i]) << i;
  }
}

TEST(CarRacingSimTest, RestoreReproducesTheFutureBitwise) {
  CarRacingSim sim;
  ASSERT_TRUE(sim.Reset(4).ok());
  PurePursuit driver(sim.track(), 60);
  for (int i = 0; i < 200; ++i) {
    ASSERT_TRUE(sim.Step(driver.Act(sim.hull_x(), sim.hull_y(),
                                    sim.hull_angle(), sim.speed()))
                    .ok());
  }
  const SimSnapshot snap = sim.Snapshot();
  const double return_at_snap = sim.total_reward();
  const int visited_at_snap = sim.tiles_visited();
  RandomPolicy policy(DeriveSeed(7, {}));
  std::vector<Action> future;
  for (int i = 0; i < 150; ++i) future.push_back(policy.Next());
  const Trace original = RunActions(&sim, future);

  // Restoring the same sim many times (Monte-Carlo use) and restoring into a
  // fresh sim give the same future.
  for (int k = 0; k < 3; ++k) {
    ASSERT_TRUE(sim.Restore(snap).ok());
    EXPECT_EQ(sim.steps(), 200);
    EXPECT_EQ(sim.total_reward(), return_at_snap);
    EXPECT_EQ(sim.tiles_visited(), visited_at_snap);
    ExpectSame(original, RunActions(&sim, future));
  }
  CarRacingSim fresh;
  ASSERT_TRUE(fresh.Restore(snap).ok());
  ExpectSame(original, RunActions(&fresh, future));
  // Forward restore (the log is a prefix): only the suffix is replayed.
  CarRacingSim partial;
  partial.Reset(snap.track);
  for (int i = 0; i < 50; ++i) ASSERT_TRUE(partial.Step(snap.actions[i]).ok());
  ASSERT_TRUE(partial.Restore(snap).ok());
  ExpectSame(original, RunActions(&partial, future));

  EXPECT_EQ(sim.Restore(SimSnapshot{}).code(), StatusCode::kInvalidArgument);
}

TEST(CarRacingSimTest, BadActionsAreRejectedAndChangeNothing) {
  CarRacingSim sim;
  EXPECT_EQ(sim.Step({0, 0, 0}).status().code(),
            StatusCode::kFailedPrecondition);
  ASSERT_TRUE(sim.Reset(0).ok());
  const double x = sim.hull_x();
  const Action bad[] = {
      {std::nanf(""), 0, 0}, {1.5f, 0, 0},  {-1.01f, 0, 0}, {0, -0.1f, 0},
      {0, 1.2f, 0},          {0, 0, -0.5f}, {0, 0, 2},      {0, INFINITY, 0}};
  for (const Action& a : bad) {
    EXPECT_EQ(sim.Step(a).status().code(), StatusCode::kInvalidArgument);
  }
  EXPECT_EQ(sim.steps(), 0);
  EXPECT_EQ(sim.hull_x(), x);
  EXPECT_TRUE(sim.Step({-1, 1, 1}).ok());
}

TEST(ActionTest, DiscreteSetMatchesThePaper) {
  ASSERT_EQ(DiscreteActions().size(), 12u);
  EXPECT_EQ(*DiscreteAction(0), (Action{-1, 1, 0.2f}));
  EXPECT_EQ(*DiscreteAction(4), (Action{0, 1, 0}));
  EXPECT_EQ(*DiscreteAction(8), (Action{1, 0, 0.2f}));
  EXPECT_EQ(*DiscreteAction(11), (Action{1, 0, 0}));
  // A stronger brake changes the six braking actions only.
  for (int i = 0; i < kNumDiscreteActions; ++i) {
    Action expected = *DiscreteAction(i);
    if (expected.brake > 0) expected.brake = 0.8f;
    EXPECT_EQ(*DiscreteAction(i, 0.8f), expected) << i;
  }
  EXPECT_EQ(DiscreteAction(0, 0).status().code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(DiscreteAction(0, 1.5f).status().code(),
            StatusCode::kInvalidArgument);
  for (const Action& a : DiscreteActions()) EXPECT_TRUE(ValidateAction(a).ok());
  EXPECT_EQ(DiscreteAction(-1).status().code(), StatusCode::kOutOfRange);
  EXPECT_EQ(DiscreteAction(12).status().code(), StatusCode::kOutOfRange);
}

// The paper's steer {-1, 0, +1} gives the paper's table in its order; finer
// steer values cross the same four gas/brake groups, steer fastest.
TEST(ActionTest, DiscreteSetsCrossSteerWithThePapersGroups) {
  const DiscreteActionSet paper;
  ASSERT_EQ(paper.size(), kNumDiscreteActions);
  auto defaulted = DiscreteActionSet::Create({}, 0.8f);
  ASSERT_TRUE(defaulted.ok()) << defaulted.status();
  for (int i = 0; i < kNumDiscreteActions; ++i) {
    EXPECT_EQ(*paper.At(i), DiscreteActions()[i]) << i;
    EXPECT_EQ(*defaulted->At(i), *DiscreteAction(i, 0.8f)) << i;
    EXPECT_EQ(paper.Brakes(i), DiscreteActions()[i].brake > 0) << i;
  }
  auto fine = DiscreteActionSet::Create({-1, -0.2f, 0, 0.2f, 1}, 0.8f);
  ASSERT_TRUE(fine.ok()) << fine.status();
  ASSERT_EQ(fine->size(), 20);
  EXPECT_EQ(*fine->At(0), (Action{-1, 1, 0.8f}));
  EXPECT_EQ(*fine->At(1), (Action{-0.2f, 1, 0.8f}));
  EXPECT_EQ(*fine->At(8), (Action{0.2f, 1, 0}));
  EXPECT_EQ(*fine->At(12), (Action{0, 0, 0.8f}));
  EXPECT_EQ(*fine->At(19), (Action{1, 0, 0}));
  for (int i = 0; i < fine->size(); ++i) {
    EXPECT_TRUE(ValidateAction(*fine->At(i)).ok()) << i;
    EXPECT_EQ(fine->Brakes(i), fine->At(i)->brake > 0) << i;
  }
  EXPECT_EQ(fine->At(20).status().code(), StatusCode::kOutOfRange);
  EXPECT_EQ(fine->At(-1).status().code(), StatusCode::kOutOfRange);
  EXPECT_FALSE(fine->Brakes(20));

  EXPECT_EQ(paper.Name(0), "left + gas + brake");
  EXPECT_EQ(paper.Name(10), "straight + coast");
  EXPECT_EQ(fine->Name(1), "left 0.2 + gas + brake");
  EXPECT_EQ(fine->Name(18), "right 0.2 + coast");
  EXPECT_EQ(fine->Name(19), "right + coast");
  EXPECT_EQ(fine->Name(20), "action 20");

  const std::vector<float> refused[] = {
      {0, 0}, {1, 0}, {-1.5f, 0, 1}, {0, NAN}, {1, 2, 3, 4, 5, 6, 7, 8, 9, 10}};
  for (const std::vector<float>& steer : refused) {
    EXPECT_EQ(DiscreteActionSet::Create(steer, 0.8f).status().code(),
              StatusCode::kInvalidArgument)
        << steer.size();
  }
  EXPECT_EQ(DiscreteActionSet::Create({-1, 1}, 0).status().code(),
            StatusCode::kInvalidArgument);
}

TEST(ActionTest, ParsesText) {
  StatusOr<Action> a = ParseAction("-0.5,1,0");
  ASSERT_TRUE(a.ok());
  EXPECT_EQ(*a, (Action{-0.5f, 1, 0}));
  EXPECT_FALSE(ParseAction("0,1").ok());
  EXPECT_FALSE(ParseAction("0,x,0").ok());
  EXPECT_FALSE(ParseAction("2,0,0").ok());
}

}  // namespace
}  // namespace xgdrl::env
