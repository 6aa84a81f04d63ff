#include "explainer/introspection.h"

#include <gtest/gtest.h>

#include <cmath>

#include "explainer/explanation.h"
#include "explainer/ground_truth.h"

namespace xgdrl::explainer {
namespace {

TEST(IntrospectTest, HandComputedValues) {
  // Q = R_T: one step from the goal -> 1.
  EXPECT_DOUBLE_EQ(Introspect(100, 100, 0).raw, 1.0);
  // Q = R_T / 10: 1 + 0.5 * (-1) = 0.5.
  EXPECT_DOUBLE_EQ(Introspect(10, 100, 0).raw, 0.5);
  // Q = R_T / 100: 0, the rectifier's lower edge.
  EXPECT_NEAR(Introspect(1, 100, 0).raw, 0.0, 1e-15);
  // Q = 10 R_T: raw 1.5, rectified to 1.
  const IntrospectionValue big = Introspect(1000, 100, 0);
  EXPECT_DOUBLE_EQ(big.raw, 1.5);
  EXPECT_DOUBLE_EQ(big.rectified, 1.0);
  // Q = R_T / 1000: raw -0.5, rectified to 0, still defined.
  const IntrospectionValue small = Introspect(0.1, 100, 0);
  EXPECT_NEAR(small.raw, -0.5, 1e-12);
  EXPECT_DOUBLE_EQ(small.rectified, 0.0);
  EXPECT_TRUE(small.defined);
}

TEST(IntrospectTest, SigmaScalesTheRawValue) {
  // (1 - 0.2) * 0.5 = 0.4; (1 - 0.2) * 1.5 = 1.2 -> rectified 1.
  EXPECT_NEAR(Introspect(10, 100, 0.2).raw, 0.4, 1e-12);
  EXPECT_NEAR(Introspect(1000, 100, 0.2).raw, 1.2, 1e-12);
  EXPECT_DOUBLE_EQ(Introspect(1000, 100, 0.2).rectified, 1.0);
}

TEST(IntrospectTest, NonPositiveQOrGoalGivesZeroUndefined) {
  for (double q : {0.0, -1.0, -1e6}) {
    const IntrospectionValue v = Introspect(q, 100, 0);
    EXPECT_FALSE(v.defined);
    EXPECT_EQ(v.raw, 0.0);
    EXPECT_EQ(v.rectified, 0.0);
  }
  EXPECT_FALSE(Introspect(5, 0, 0).defined);
  EXPECT_FALSE(Introspect(-5, -10, 0).defined);  // ratio > 0 but R_T <= 0
  EXPECT_FALSE(Introspect(std::nan(""), 10, 0).defined);
}

TEST(RollingMinMaxTest, NormalizesOverTheWindowOnly) {
  RollingMinMax window(2);
  EXPECT_FALSE(window.range().valid);
  EXPECT_EQ(RollingMinMax::Normalize(0.7, window.range()), 0.0);
  window.AddState({0.2, 0.5});
  window.AddState({1.0, -0.3});
  RollingMinMax::Range r = window.range();
  ASSERT_TRUE(r.valid);
  EXPECT_DOUBLE_EQ(r.min, -0.3);
  EXPECT_DOUBLE_EQ(r.max, 1.0);
  EXPECT_DOUBLE_EQ(RollingMinMax::Normalize(0.5, r), 0.8 / 1.3);
  EXPECT_DOUBLE_EQ(RollingMinMax::Normalize(-0.3, r), 0.0);
  EXPECT_DOUBLE_EQ(RollingMinMax::Normalize(1.0, r), 1.0);
  // A third state pushes out the first: min -0.3 stays, max 1.0 stays,
  // then a fourth drops the -0.3 state.
  window.AddState({0.4, 0.6});
  window.AddState({0.45, 0.55});
  r = window.range();
  EXPECT_EQ(r.states, 2u);
  EXPECT_DOUBLE_EQ(r.min, 0.4);
  EXPECT_DOUBLE_EQ(r.max, 0.6);
  EXPECT_DOUBLE_EQ(RollingMinMax::Normalize(0.5, r), 0.5);
  EXPECT_DOUBLE_EQ(RollingMinMax::Normalize(2.0, r), 1.0);  // clamped
}

TEST(RollingMinMaxTest, NoSpreadIsInvalid) {
  RollingMinMax window(4);
  window.AddState({0.3, 0.3, 0.3});
  EXPECT_FALSE(window.range().valid);
  EXPECT_EQ(RollingMinMax::Normalize(0.3, window.range()), 0.0);
}

ExplainInputs Inputs() {
  ExplainInputs in;
  // R_T = 100: action 0 has Q = 100 (P 1), action 1 Q = 10 (0.5), action 2
  // Q = -3 (undefined -> 0), action 3 Q = 1000 (raw 1.5, greedy).
  in.q = {100, 10, -3, 1000};
  in.p = {0.9f, 0.6f, 0.1f, 0.95f};
  in.goal = {100, "test goal"};
  in.weights_version = 7;
  return in;
}

TEST(BuildExplanationTest, PerActionValuesAndGreedy) {
  RollingMinMax window(8);
  StatusOr<proto::Explanation> e = BuildExplanation(Inputs(), &window);
  ASSERT_TRUE(e.ok()) << e.status();
  EXPECT_EQ(e->greedy_action(), 3u);
  EXPECT_EQ(e->asked_action(), 3u);
  EXPECT_EQ(e->weights_version(), 7u);
  ASSERT_EQ(e->actions_size(), 4);
  EXPECT_DOUBLE_EQ(e->actions(0).p_introspection_raw(), 1.0);
  EXPECT_DOUBLE_EQ(e->actions(1).p_introspection_rectified(), 0.5);
  EXPECT_FALSE(e->actions(2).introspection_defined());
  EXPECT_EQ(e->actions(2).p_introspection_rectified(), 0.0);
  EXPECT_DOUBLE_EQ(e->actions(3).p_introspection_rectified(), 1.0);
  // Reference set = this state's raw values {1, 0.5, 0, 1.5}.
  ASSERT_TRUE(e->normalization().valid());
  EXPECT_DOUBLE_EQ(e->normalization().min(), 0.0);
  EXPECT_DOUBLE_EQ(e->normalization().max(), 1.5);
  EXPECT_DOUBLE_EQ(e->actions(1).p_introspection_normalized(), 0.5 / 1.5);
  EXPECT_FLOAT_EQ(e->actions(1).p_learning(), 0.6f);
  EXPECT_NE(e->text().find("action 3"), std::string::npos) << e->text();
  EXPECT_NE(e->text().find("0.95 learning-based"), std::string::npos)
      << e->text();
}

// Actions are named by the set in the inputs (null: the paper's 12).
TEST(BuildExplanationTest, ActionNamesFollowTheActionSet) {
  RollingMinMax window(8);
  StatusOr<proto::Explanation> paper = BuildExplanation(Inputs(), &window);
  ASSERT_TRUE(paper.ok()) << paper.status();
  EXPECT_EQ(paper->actions(0).name(), "left + gas + brake");
  EXPECT_EQ(paper->actions(3).name(), "left + gas");

  auto fine = env::DiscreteActionSet::Create({-1, -0.2f, 0, 0.2f, 1}, 0.8f);
  ASSERT_TRUE(fine.ok());
  ExplainInputs in = Inputs();
  in.q.resize(20, 1.0f);
  in.p.resize(20, 0.5f);
  in.actions = &*fine;
  StatusOr<proto::Explanation> e = BuildExplanation(in, &window);
  ASSERT_TRUE(e.ok()) << e.status();
  ASSERT_EQ(e->actions_size(), 20);
  EXPECT_EQ(e->actions(1).name(), "left 0.2 + gas + brake");
  EXPECT_EQ(e->actions(3).name(), "right 0.2 + gas + brake");
  EXPECT_EQ(e->actions(18).name(), "right 0.2 + coast");
  EXPECT_NE(e->text().find("right 0.2 + gas + brake"), std::string::npos)
      << e->text();
}

TEST(BuildExplanationTest, WhyNotComparesBothActions) {
  RollingMinMax window(8);
  ExplainInputs in = Inputs();
  in.question = proto::WHY_NOT;
  in.action = 2;
  StatusOr<proto::Explanation> e = BuildExplanation(in, &window);
  ASSERT_TRUE(e.ok()) << e.status();
  const std::string& t = e->text();
  EXPECT_NE(t.find("Why not action 2"), std::string::npos) << t;
  EXPECT_NE(t.find("0.95 vs 0.10 (difference +0.85)"), std::string::npos) << t;
  // Q <= 0 is stated, with P = 0.
  EXPECT_NE(t.find("Introspection gives 0 for action 2"), std::string::npos)
      << t;
  EXPECT_NE(t.find("<= 0"), std::string::npos) << t;
}

TEST(BuildExplanationTest, TilesLeftBehindAreStatedAndChangeNoProbability) {
  RollingMinMax window(8);
  ExplainInputs in = Inputs();
  in.s = {0.8f, 0.7f, 0.6f, 0.5f};
  StatusOr<proto::Explanation> unknown = BuildExplanation(in, &window);
  ASSERT_TRUE(unknown.ok()) << unknown.status();
  EXPECT_FALSE(unknown->has_tiles_left_behind());
  EXPECT_EQ(unknown->text().find("tiles behind"), std::string::npos);

  in.tiles_left_behind = 4;
  StatusOr<proto::Explanation> e = BuildExplanation(in, &window);
  ASSERT_TRUE(e.ok()) << e.status();
  EXPECT_EQ(e->tiles_left_behind(), 4u);
  EXPECT_FLOAT_EQ(e->actions(3).p_success(), 0.5f);  // the network's
  EXPECT_NE(e->text().find("left 4 tiles behind unvisited"), std::string::npos)
      << e->text();
  in.tiles_left_behind = -1;
  EXPECT_EQ(BuildExplanation(in, &window).status().code(),
            StatusCode::kInvalidArgument);
}

TEST(BuildExplanationTest, TheLapLeftIsReportedWhenKnown) {
  RollingMinMax window(8);
  ExplainInputs in = Inputs();
  StatusOr<proto::Explanation> unknown = BuildExplanation(in, &window);
  ASSERT_TRUE(unknown.ok()) << unknown.status();
  EXPECT_FALSE(unknown->has_lap_left());
  in.lap_left = 0.25f;
  StatusOr<proto::Explanation> e = BuildExplanation(in, &window);
  ASSERT_TRUE(e.ok()) << e.status();
  EXPECT_FLOAT_EQ(e->lap_left(), 0.25f);
  for (float bad : {-0.5f, 1.5f, std::nanf("")}) {
    in.lap_left = bad;
    EXPECT_EQ(BuildExplanation(in, &window).status().code(),
              StatusCode::kInvalidArgument)
        << bad;
  }
}

TEST(BuildExplanationTest, RejectsBadQuestions) {
  RollingMinMax window(8);
  ExplainInputs in = Inputs();
  in.question = proto::WHY_NOT;  // no action
  EXPECT_EQ(BuildExplanation(in, &window).status().code(),
            StatusCode::kInvalidArgument);
  in.action = 4;  // out of range
  EXPECT_EQ(BuildExplanation(in, &window).status().code(),
            StatusCode::kInvalidArgument);
  in = Inputs();
  in.p = {0.5f};  // size mismatch
  EXPECT_EQ(BuildExplanation(in, &window).status().code(),
            StatusCode::kInvalidArgument);
}

TEST(WilsonTest, HandComputedIntervals) {
  // 5/10: center 0.5, half 1.96/1.38415 * sqrt(0.025 + 0.0096) = 0.2634.
  WilsonInterval ci = Wilson(5, 10);
  EXPECT_NEAR(ci.low, 0.2366, 1e-4);
  EXPECT_NEAR(ci.high, 0.7634, 1e-4);
  ci = Wilson(0, 10);
  EXPECT_NEAR(ci.low, 0.0, 1e-9);
  EXPECT_NEAR(ci.high, 0.2775, 1e-4);
  ci = Wilson(10, 10);
  EXPECT_NEAR(ci.low, 0.7225, 1e-4);
  EXPECT_NEAR(ci.high, 1.0, 1e-9);
  ci = Wilson(0, 0);
  EXPECT_EQ(ci.low, 0.0);
  EXPECT_EQ(ci.high, 1.0);
}

TEST(GroundTruthCostTest, BoundsWorstCase) {
  GroundTruthOptions o;
  o.rollouts_per_action = 64;
  o.state.num_actions = 12;
  o.epsilon = 0.1;
  EXPECT_EQ(GroundTruthCost(o, 300), 64u * 12 * 300);
  o.horizon_steps = 20;
  EXPECT_EQ(GroundTruthCost(o, 300), 64u * 12 * 20);
  EXPECT_EQ(GroundTruthCost(o, 5), 64u * 12 * 5);
  // Greedy rollouts are simulated once per action; subsets count theirs.
  o.epsilon = 0;
  EXPECT_EQ(GroundTruthCost(o, 300), 12u * 20);
  o.first_actions = {3};
  EXPECT_EQ(GroundTruthCost(o, 300), 20u);
}

}  // namespace
}  // namespace xgdrl::explainer
