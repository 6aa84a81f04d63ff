#include "learner/targets.h"

#include <algorithm>
#include <cmath>

#include "common/check.h"

namespace xgdrl::learner {

void BatchScalars::Resize(int n) {
  keys.resize(n);
  actions.resize(n);
  rewards.resize(n);
  terminal.resize(n);
  truncated.resize(n);
  lap_finished.resize(n);
  importance_weights.resize(n);
  steps.resize(n);
  bootstrap_steps.resize(n, 1);
  lap_left.resize(n, -1.0f);
  next_lap_left.resize(n, -1.0f);
}

ScalarsView MakeView(const BatchScalars& s, int begin, int n) {
  XG_CHECK(begin >= 0 && n >= 0 && begin + n <= s.n())
      << "view [" << begin << ", " << begin + n << ") of " << s.n();
  ScalarsView v;
  v.actions = s.actions.data() + begin;
  v.rewards = s.rewards.data() + begin;
  v.terminal = s.terminal.data() + begin;
  v.truncated = s.truncated.data() + begin;
  v.lap_finished = s.lap_finished.data() + begin;
  v.importance_weights = s.importance_weights.data() + begin;
  v.steps = s.steps.data() + begin;
  v.bootstrap_steps = s.bootstrap_steps.data() + begin;
  v.n = n;
  return v;
}

namespace {

// gamma^k for a transition spanning k agent steps.
float Discount(float gamma, const ScalarsView& batch, int i) {
  const uint32_t k =
      batch.bootstrap_steps != nullptr ? batch.bootstrap_steps[i] : 1;
  return k <= 1 ? gamma : std::pow(gamma, static_cast<float>(k));
}

}  // namespace

void ArgmaxPerColumn(const nn::ConstMatrixMapT<float>& values,
                     std::vector<int32_t>* argmax) {
  argmax->resize(values.cols());
  for (Eigen::Index i = 0; i < values.cols(); ++i) {
    Eigen::Index best = 0;
    values.col(i).maxCoeff(&best);  // first maximum on ties
    (*argmax)[i] = static_cast<int32_t>(best);
  }
}

void ComputeQTargets(const ScalarsView& batch, float gamma,
                     const nn::ConstMatrixMapT<float>& next_q_target,
                     const std::vector<int32_t>* greedy,
                     std::vector<float>* targets) {
  const int n = batch.n;
  XG_CHECK(next_q_target.cols() == n)
      << "next_q_target has " << next_q_target.cols() << " columns";
  XG_CHECK(greedy == nullptr || static_cast<int>(greedy->size()) == n);
  targets->resize(n);
  for (int i = 0; i < n; ++i) {
    float y = batch.rewards[i];
    if (!batch.terminal[i]) {
      const float next = greedy != nullptr ? next_q_target((*greedy)[i], i)
                                           : next_q_target.col(i).maxCoeff();
      y += Discount(gamma, batch, i) * next;
    }
    (*targets)[i] = y;
  }
}

void ComputePTargets(const ScalarsView& batch, PTargetMode mode, float gamma_p,
                     const nn::ConstMatrixMapT<float>& next_p_target,
                     const ExplainedPolicy& policy,
                     std::vector<float>* targets) {
  const int n = batch.n;
  XG_CHECK(next_p_target.cols() == n)
      << "next_p_target has " << next_p_target.cols() << " columns";
  XG_CHECK(mode == PTargetMode::kPaper ||
           (policy.greedy != nullptr &&
            static_cast<int>(policy.greedy->size()) == n))
      << "success targets need the explained policy's greedy actions";
  const float eps = policy.epsilon;
  targets->resize(n);
  for (int i = 0; i < n; ++i) {
    const float discount = Discount(gamma_p, batch, i);
    float y = 0.0f;
    if (mode == PTargetMode::kPaper) {
      y = batch.rewards[i] + (batch.terminal[i]
                                  ? 0.0f
                                  : discount * next_p_target.col(i).maxCoeff());
    } else if (batch.lap_finished[i]) {
      // The lap is k - 1 steps on from s': gamma_p^(k-1).
      const uint32_t k =
          batch.bootstrap_steps != nullptr ? batch.bootstrap_steps[i] : 1;
      y = k <= 1 ? 1.0f : std::pow(gamma_p, static_cast<float>(k - 1));
    } else if (!batch.terminal[i] &&
               (!batch.truncated[i] || (policy.next_time_left != nullptr &&
                                        policy.next_time_left[i] > 0))) {
      float expected = next_p_target((*policy.greedy)[i], i);
      if (eps > 0) {
        expected = (1.0f - eps) * expected + eps * next_p_target.col(i).mean();
      }
      y = discount * expected;
    }
    (*targets)[i] = y;
  }
}

}  // namespace xgdrl::learner
