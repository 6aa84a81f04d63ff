// Building an answer to "why action A?" / "why not action B?" from the
// Q-values and P-network outputs of one state: per action Q, the
// learning-based P, the introspection-based P (raw, rectified, min-max
// normalised over the reference window), the greedy action, and the
// plain-language text (explainer/introspection.h for the formulas).
// Pure functions apart from the window, which the caller owns and guards.
#ifndef XGDRL_EXPLAINER_EXPLANATION_H_
#define XGDRL_EXPLAINER_EXPLANATION_H_

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "common/status.h"
#include "env/action.h"
#include "explainer/calibration.h"
#include "explainer/introspection.h"
#include "proto/explain.pb.h"

namespace xgdrl::explainer {

// R_T of the introspection formula and where it came from (paper mode: the
// episode's running return; success mode: the configured return of a
// finished lap).
struct GoalReward {
  double value = 0;
  std::string source;
};

struct ExplainInputs {
  proto::Question question = proto::WHY;
  std::optional<int> action;  // WHY: default greedy; WHY_NOT: required
  std::vector<float> q;       // one per action
  std::vector<float> p;       // P-network outputs, or empty (no P-network)
  std::vector<float> s;       // success-network outputs, or empty
  // env::TilesLeftBehind of the state, when the source knows it (the
  // frames do not show it): the lap then ends only on the car's next pass
  // over those tiles, which the text says.
  std::optional<int> tiles_left_behind;
  // env::LapLeftFraction of the state, when the source knows it (in [0, 1];
  // the success network's second side input).
  std::optional<float> lap_left;
  GoalReward goal;
  double sigma = 0;
  uint64_t weights_version = 0;
  // Calibration maps (borrowed; null or empty: raw values only). Methods
  // with a map get a CalibratedEstimate per action, and the text names the
  // calibrated numbers as such.
  const CalibrationSet* calibration = nullptr;
  // Names the actions (borrowed; null: the paper's 12).
  const env::DiscreteActionSet* actions = nullptr;
};

// Method names shared by the evaluator's scores and the calibration maps.
inline constexpr char kMethodLearning[] = "learning";
inline constexpr char kMethodSuccess[] = "success";
inline constexpr char kMethodRectified[] = "introspection_rectified";
inline constexpr char kMethodNormalized[] = "introspection_normalized";

// Adds this state's raw introspection values to `window` (the reference
// set then holds it and the states before it, never later ones) and fills
// every field but `state` and `frames`. InvalidArgument for an unknown
// question, a missing or out-of-range action, or mismatched sizes.
StatusOr<proto::Explanation> BuildExplanation(const ExplainInputs& inputs,
                                              RollingMinMax* window);

// The plain-language answer for explanation.question (also stored in
// explanation.text by BuildExplanation).
std::string ExplanationText(const proto::Explanation& explanation);

// The plain-language summary of a ground-truth reply: per action the
// empirical lap-finish probability with its Wilson interval next to both
// estimates.
std::string GroundTruthText(const proto::GroundTruthReply& reply,
                            const std::string& source);

}  // namespace xgdrl::explainer

#endif  // XGDRL_EXPLAINER_EXPLANATION_H_
