#include "explainer/explanation.h"

#include <cstdio>
#include <sstream>

#include "explainer/state_input.h"

namespace xgdrl::explainer {
namespace {

std::string Fixed(double v, int digits = 2) {
  char buffer[64];
  std::snprintf(buffer, sizeof(buffer), "%.*f", digits, v);
  return buffer;
}

std::string Signed(double v) {
  char buffer[64];
  std::snprintf(buffer, sizeof(buffer), "%+.2f", v);
  return buffer;
}

std::string Describe(const proto::ActionExplanation& a) {
  return "action " + std::to_string(a.action()) + " (" + a.name() + ")";
}

const proto::CalibratedEstimate* Calibrated(const proto::ActionExplanation& a,
                                            const std::string& method) {
  for (const proto::CalibratedEstimate& c : a.calibrated()) {
    if (c.method() == method) return &c;
  }
  return nullptr;
}

// " (calibrated 0.78, 95% 0.70-0.85)" or "".
std::string CalibratedNote(const proto::ActionExplanation& a,
                           const std::string& method) {
  const proto::CalibratedEstimate* c = Calibrated(a, method);
  if (c == nullptr) return "";
  return " (calibrated " + Fixed(c->value()) + ", 95% " + Fixed(c->low()) +
         "-" + Fixed(c->high()) + ")";
}

// "0.81 success network (calibrated 0.78, 95% 0.70-0.85), 0.73
// learning-based, 0.41 introspection (0.55 normalised)".
std::string Probabilities(const proto::Explanation& e,
                          const proto::ActionExplanation& a) {
  std::ostringstream out;
  if (a.has_p_success()) {
    out << Fixed(a.p_success()) << " success network"
        << CalibratedNote(a, kMethodSuccess) << ", ";
  }
  if (e.p_learning_available()) {
    out << Fixed(a.p_learning()) << " learning-based (P network)"
        << CalibratedNote(a, kMethodLearning) << ", ";
  }
  out << Fixed(a.p_introspection_rectified()) << " introspection-based"
      << CalibratedNote(a, kMethodRectified);
  if (e.normalization().valid()) {
    out << " (" << Fixed(a.p_introspection_normalized()) << " normalised"
        << CalibratedNote(a, kMethodNormalized) << ")";
  }
  return out.str();
}

std::string UndefinedNote(const proto::Explanation& e,
                          const proto::ActionExplanation& a) {
  if (a.introspection_defined()) return "";
  if (e.goal_reward() <= 0) {
    return " Introspection gives 0 for " + Describe(a) +
           " because R_T = " + Fixed(e.goal_reward()) +
           " <= 0 (log10(Q/R_T) is undefined).";
  }
  return " Introspection gives 0 for " + Describe(a) +
         " because its Q = " + Fixed(a.q(), 3) +
         " <= 0 (log10(Q/R_T) is undefined).";
}

std::string Footer(const proto::Explanation& e) {
  std::ostringstream out;
  out << " [R_T = " << Fixed(e.goal_reward()) << ", " << e.goal_reward_source()
      << "; sigma = " << Fixed(e.sigma()) << "; normalised over "
      << e.normalization().reference();
  if (e.normalization().valid()) {
    out << ", raw min " << Fixed(e.normalization().min(), 3) << " max "
        << Fixed(e.normalization().max(), 3);
  } else {
    out << " (no spread yet: normalised values are 0)";
  }
  out << "; weights v" << e.weights_version() << "]";
  return out.str();
}

}  // namespace

StatusOr<proto::Explanation> BuildExplanation(const ExplainInputs& inputs,
                                              RollingMinMax* window) {
  const int n = static_cast<int>(inputs.q.size());
  if (n < 1) return InvalidArgumentError("no Q-values");
  if (!inputs.p.empty() && static_cast<int>(inputs.p.size()) != n) {
    return InvalidArgumentError("P-network and Q-network sizes differ");
  }
  if (!inputs.s.empty() && static_cast<int>(inputs.s.size()) != n) {
    return InvalidArgumentError("success network and Q-network sizes differ");
  }
  if (inputs.question != proto::WHY && inputs.question != proto::WHY_NOT) {
    return InvalidArgumentError("question must be WHY or WHY_NOT");
  }
  int greedy = 0;
  for (int i = 1; i < n; ++i) {
    if (inputs.q[i] > inputs.q[greedy]) greedy = i;
  }
  int asked = greedy;
  if (inputs.action.has_value()) {
    asked = *inputs.action;
    if (asked < 0 || asked >= n) {
      return InvalidArgumentError("unknown action " + std::to_string(asked) +
                                  " (actions are 0.." + std::to_string(n - 1) +
                                  ")");
    }
  } else if (inputs.question == proto::WHY_NOT) {
    return InvalidArgumentError("why-not needs the alternative action");
  }

  proto::Explanation e;
  e.set_question(inputs.question);
  e.set_weights_version(inputs.weights_version);
  e.set_greedy_action(greedy);
  e.set_asked_action(asked);
  e.set_goal_reward(inputs.goal.value);
  e.set_goal_reward_source(inputs.goal.source);
  e.set_sigma(inputs.sigma);
  e.set_p_learning_available(!inputs.p.empty());
  if (inputs.tiles_left_behind.has_value()) {
    if (*inputs.tiles_left_behind < 0) {
      return InvalidArgumentError("tiles_left_behind must be >= 0");
    }
    e.set_tiles_left_behind(static_cast<uint32_t>(*inputs.tiles_left_behind));
  }
  if (inputs.lap_left.has_value()) {
    if (!(*inputs.lap_left >= 0.0f && *inputs.lap_left <= 1.0f)) {
      return InvalidArgumentError("lap_left must be in [0, 1]");
    }
    e.set_lap_left(*inputs.lap_left);
  }
  std::vector<IntrospectionValue> values(n);
  std::vector<double> raw(n);
  for (int i = 0; i < n; ++i) {
    values[i] = Introspect(inputs.q[i], inputs.goal.value, inputs.sigma);
    raw[i] = values[i].raw;
  }
  window->AddState(raw);
  const RollingMinMax::Range range = window->range();
  proto::NormalizationInfo* norm = e.mutable_normalization();
  norm->set_valid(range.valid);
  norm->set_min(range.min);
  norm->set_max(range.max);
  norm->set_states(static_cast<uint32_t>(range.states));
  norm->set_reference(
      "the raw values of all actions in the last " +
      std::to_string(range.states) + " explained states (window " +
      std::to_string(window->window_states()) + ", this one included)");
  static const env::DiscreteActionSet kPaper;
  const env::DiscreteActionSet& names =
      inputs.actions != nullptr ? *inputs.actions : kPaper;
  for (int i = 0; i < n; ++i) {
    proto::ActionExplanation* a = e.add_actions();
    a->set_action(i);
    a->set_name(names.Name(i));
    a->set_q(inputs.q[i]);
    a->set_p_learning(inputs.p.empty() ? 0.0f : inputs.p[i]);
    a->set_p_introspection_raw(values[i].raw);
    a->set_p_introspection_rectified(values[i].rectified);
    a->set_p_introspection_normalized(
        RollingMinMax::Normalize(values[i].raw, range));
    a->set_introspection_defined(values[i].defined);
    if (!inputs.s.empty()) a->set_p_success(inputs.s[i]);
    const CalibrationSet* cal = inputs.calibration;
    if (cal != nullptr && !cal->empty()) {
      auto add = [&](const char* method, double raw) {
        if (cal->has(method)) *a->add_calibrated() = cal->Apply(method, raw);
      };
      if (a->has_p_success()) add(kMethodSuccess, a->p_success());
      if (!inputs.p.empty()) add(kMethodLearning, a->p_learning());
      add(kMethodRectified, a->p_introspection_rectified());
      add(kMethodNormalized, a->p_introspection_normalized());
    }
  }
  e.set_text(ExplanationText(e));
  return e;
}

std::string ExplanationText(const proto::Explanation& e) {
  if (e.actions_size() == 0) return "";
  const proto::ActionExplanation& greedy = e.actions(e.greedy_action());
  const proto::ActionExplanation& asked = e.actions(e.asked_action());
  std::ostringstream out;
  if (e.question() == proto::WHY_NOT) {
    if (asked.action() == greedy.action()) {
      out << "Why not " << Describe(asked)
          << "? It is what the agent would do: "
          << "it has the highest Q (" << Fixed(asked.q(), 3)
          << "). Its probability of finishing the lap: "
          << Probabilities(e, asked) << ".";
    } else {
      out << "Why not " << Describe(asked) << " instead of " << Describe(greedy)
          << "? The agent prefers " << greedy.name()
          << " because its Q is higher (" << Fixed(greedy.q(), 3) << " vs "
          << Fixed(asked.q(), 3) << "). Probability of finishing the lap, "
          << greedy.name() << " vs " << asked.name() << ":";
      if (greedy.has_p_success()) {
        out << " success network " << Fixed(greedy.p_success()) << " vs "
            << Fixed(asked.p_success()) << " (difference "
            << Signed(greedy.p_success() - asked.p_success()) << ")";
        const proto::CalibratedEstimate* cg =
            Calibrated(greedy, kMethodSuccess);
        const proto::CalibratedEstimate* ca = Calibrated(asked, kMethodSuccess);
        if (cg != nullptr && ca != nullptr) {
          out << ", calibrated " << Fixed(cg->value()) << " vs "
              << Fixed(ca->value());
        }
        out << ";";
      }
      if (e.p_learning_available()) {
        out << " learning-based " << Fixed(greedy.p_learning()) << " vs "
            << Fixed(asked.p_learning()) << " (difference "
            << Signed(greedy.p_learning() - asked.p_learning()) << ");";
      }
      out << " introspection-based "
          << Fixed(greedy.p_introspection_rectified()) << " vs "
          << Fixed(asked.p_introspection_rectified()) << " (difference "
          << Signed(greedy.p_introspection_rectified() -
                    asked.p_introspection_rectified())
          << ")";
      if (e.normalization().valid()) {
        out << "; normalised " << Fixed(greedy.p_introspection_normalized())
            << " vs " << Fixed(asked.p_introspection_normalized())
            << " (difference "
            << Signed(greedy.p_introspection_normalized() -
                      asked.p_introspection_normalized())
            << ")";
      }
      out << ".";
    }
    out << UndefinedNote(e, greedy);
    if (asked.action() != greedy.action()) out << UndefinedNote(e, asked);
  } else {
    if (asked.action() == greedy.action()) {
      out << "The agent chooses " << Describe(asked)
          << " because it has the highest Q (" << Fixed(asked.q(), 3) << ").";
    } else {
      out << Describe(asked)
          << " is not the agent's choice: " << Describe(greedy)
          << " has a higher Q (" << Fixed(greedy.q(), 3) << " vs "
          << Fixed(asked.q(), 3) << ").";
    }
    out << " Its probability of finishing the lap: " << Probabilities(e, asked)
        << ".";
    out << UndefinedNote(e, asked);
  }
  if (e.tiles_left_behind() > 0) {
    out << " The car has left " << e.tiles_left_behind()
        << " tiles behind unvisited: the lap ends only when it passes them "
           "again, on its next time round.";
  }
  out << Footer(e);
  return out.str();
}

std::string GroundTruthText(const proto::GroundTruthReply& reply,
                            const std::string& source) {
  std::ostringstream out;
  const int k = reply.actions_size() > 0 ? reply.actions(0).rollouts() : 0;
  out << "Monte-Carlo ground truth from " << source << " at agent step "
      << reply.start_step() << ": " << k
      << " rollouts per action under the explained policy (epsilon "
      << Fixed(reply.epsilon(), 3) << ", seed " << reply.seed() << ", weights v"
      << reply.weights_version() << ", " << reply.agent_steps()
      << " agent steps in " << Fixed(reply.seconds(), 1)
      << " s). Lap-finish probability per first action, with its 95% "
         "Wilson interval, next to the estimates:\n";
  const proto::Explanation& e = reply.explanation();
  for (const proto::ActionGroundTruth& a : reply.actions()) {
    char line[256];
    std::snprintf(
        line, sizeof(line),
        "  %2u %-26s MC %.2f [%.2f, %.2f] (%u/%u%s)  learning %s  "
        "introspection %.2f (normalised %.2f)%s\n",
        a.action(),
        a.action() < static_cast<uint32_t>(e.actions_size())
            ? e.actions(static_cast<int>(a.action())).name().c_str()
            : ("action " + std::to_string(a.action())).c_str(),
        a.p_monte_carlo(), a.wilson_low(), a.wilson_high(), a.lap_finished(),
        a.rollouts(),
        a.cut_by_horizon() > 0
            ? (", " + std::to_string(a.cut_by_horizon()) + " cut").c_str()
            : "",
        e.p_learning_available() ? Fixed(a.p_learning()).c_str() : "n/a",
        a.p_introspection_rectified(), a.p_introspection_normalized(),
        a.action() == e.greedy_action() ? "  <- greedy" : "");
    out << line;
  }
  return out.str();
}

}  // namespace xgdrl::explainer
