#include "explainer/introspection.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "common/check.h"

namespace xgdrl::explainer {

IntrospectionValue Introspect(double q, double goal_reward, double sigma) {
  IntrospectionValue value;
  if (!(q > 0) || !(goal_reward > 0)) return value;
  value.defined = true;
  value.raw = (1.0 - sigma) * (1.0 + 0.5 * std::log10(q / goal_reward));
  value.rectified = std::clamp(value.raw, 0.0, 1.0);
  return value;
}

RollingMinMax::RollingMinMax(size_t window_states) : window_(window_states) {
  XG_CHECK(window_states >= 1) << "empty normalisation window";
}

void RollingMinMax::AddState(const std::vector<double>& raw_values) {
  states_.push_back(raw_values);
  while (states_.size() > window_) states_.pop_front();
}

RollingMinMax::Range RollingMinMax::range() const {
  Range range;
  range.states = states_.size();
  double lo = std::numeric_limits<double>::infinity();
  double hi = -lo;
  for (const std::vector<double>& state : states_) {
    for (double v : state) {
      lo = std::min(lo, v);
      hi = std::max(hi, v);
    }
  }
  if (lo <= hi) {
    range.min = lo;
    range.max = hi;
    range.valid = hi - lo > 1e-12;
  }
  return range;
}

double RollingMinMax::Normalize(double raw, const Range& range) {
  if (!range.valid) return 0;
  return std::clamp((raw - range.min) / (range.max - range.min), 0.0, 1.0);
}

}  // namespace xgdrl::explainer
