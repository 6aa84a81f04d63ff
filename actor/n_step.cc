#include "actor/n_step.h"

namespace xgdrl::actor {

void NStepAccumulator::Add(const proto::Transition& step,
                           std::vector<proto::Transition>* out) {
  if (n_ <= 1) {
    out->push_back(step);
    return;
  }
  pending_.push_back(step);
  const bool ends = step.terminal() || step.truncated() || step.lap_finished();
  if (ends) {
    while (!pending_.empty()) EmitFront(out);
  } else if (pending_.size() >= n_) {
    EmitFront(out);
  }
}

void NStepAccumulator::EmitFront(std::vector<proto::Transition>* out) {
  const proto::Transition& first = pending_.front();
  const proto::Transition& last = pending_.back();
  double reward = 0;
  double discount = 1;
  for (const proto::Transition& t : pending_) {
    reward += discount * t.reward();
    discount *= gamma_;
  }
  proto::Transition t = first;
  *t.mutable_next_obs_frame_ids() = last.next_obs_frame_ids();
  t.set_reward(static_cast<float>(reward));
  t.set_terminal(last.terminal());
  t.set_truncated(last.truncated());
  t.set_lap_finished(last.lap_finished());
  if (last.has_next_lap_left()) {
    t.set_next_lap_left(last.next_lap_left());
  } else {
    t.clear_next_lap_left();
  }
  t.set_bootstrap_steps(static_cast<uint32_t>(pending_.size()));
  out->push_back(std::move(t));
  pending_.pop_front();
}

}  // namespace xgdrl::actor
