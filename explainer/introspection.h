// The introspection-based probability of success (Cruz et al.; the fact
// sheet shared/spec/explainability.md 1c) and its min-max normalisation.
//
//   raw        = (1 - sigma) * (1 + 0.5 * log10(Q / R_T))      (Eq. 8)
//   rectified  = min(1, max(0, raw))                             (Eq. 9)
//   normalized = (raw - min) / (max - min), clamped to [0, 1]    (Eq. 4)
//
// Q <= 0 or R_T <= 0 leaves the log undefined: every form is then 0 and
// `defined` is false (the authors' code ends there through nan_to_num).
// The min and max come from a stated reference set, a rolling window of
// recently evaluated states (never future data); see RollingMinMax.
// Pure functions and a value type; RollingMinMax is not thread-safe.
#ifndef XGDRL_EXPLAINER_INTROSPECTION_H_
#define XGDRL_EXPLAINER_INTROSPECTION_H_

#include <cstddef>
#include <deque>
#include <vector>

namespace xgdrl::explainer {

struct IntrospectionValue {
  double raw = 0;
  double rectified = 0;
  bool defined = false;  // false: Q <= 0 or R_T <= 0, raw = rectified = 0
};

// REQUIRES: 0 <= sigma < 1 (checked by the caller's config validation).
IntrospectionValue Introspect(double q, double goal_reward, double sigma);

// Min and max of the raw introspection values of the last `window_states`
// states added (each state adds one value per action).
class RollingMinMax {
 public:
  struct Range {
    double min = 0;
    double max = 0;
    size_t states = 0;
    bool valid = false;  // at least one state and max - min > 1e-12
  };

  // REQUIRES: window_states >= 1.
  explicit RollingMinMax(size_t window_states);

  // Appends a state's raw values, dropping the oldest state beyond the
  // window.
  void AddState(const std::vector<double>& raw_values);
  Range range() const;
  size_t window_states() const { return window_; }

  // (raw - min) / (max - min) clamped to [0, 1]; 0 when !range.valid.
  static double Normalize(double raw, const Range& range);

 private:
  size_t window_;
  std::deque<std::vector<double>> states_;
};

}  // namespace xgdrl::explainer

#endif  // XGDRL_EXPLAINER_INTROSPECTION_H_
