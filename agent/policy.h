// LocalPolicy: the actor's copies of the learner's online Q-network and
// (optionally) the paper-mode P-network and the success network S,
// switched atomically when a new WeightsUpdate arrives (proto/wire.proto:
// `network`, `p_network` and `p_success_network` are serialized NnWeights).
// An update with a Q ensemble (`q_ensemble`, from a checkpoint) makes Q()
// the mean of the Q-values of `network` and the members.
//
// Before the first weights there is no network (version() == 0) and the
// actor acts uniformly at random: with epsilon starting at 1 that is what a
// fresh network would be used for anyway, and it keeps every actor's
// pre-training behaviour independent of any network initialisation.
//
// Batch-1 inference on the calling thread. Not thread-safe.
#ifndef XGDRL_AGENT_POLICY_H_
#define XGDRL_AGENT_POLICY_H_

#include <cstdint>
#include <memory>
#include <vector>

#include "common/state_spec.h"
#include "common/status.h"
#include "nn/network.h"
#include "proto/wire.pb.h"

namespace xgdrl::agent {

class LocalPolicy {
 public:
  // Networks must take states of `spec` (frame_stack channels of
  // frame_size^2) and give spec.num_actions outputs.
  explicit LocalPolicy(const StateSpec& spec);

  // Installs update unless its version is the one held (the learner
  // republishes; a resumed learner may reuse lower versions, so any other
  // version is taken): both networks are parsed and checked first, then
  // swapped in together. Returns true if installed, false for the version
  // already held. Errors
  // (InvalidArgument/FailedPrecondition/DataLoss) leave the old networks.
  StatusOr<bool> Install(const proto::WeightsUpdate& update);

  bool has_q() const { return q_ != nullptr; }
  bool has_p() const { return p_ != nullptr; }
  bool has_s() const { return s_ != nullptr; }
  // Q-networks Q() averages: 1 + the update's q_ensemble members (0 before
  // the first weights).
  int q_networks() const {
    return q_ == nullptr ? 0 : 1 + static_cast<int>(q_members_.size());
  }
  // Whether S takes the fraction of time left (nn extra_inputs >= 1), and
  // the part of the lap left after it (extra_inputs 2).
  bool s_time_aware() const {
    return s_ != nullptr && s_->config().extra_inputs > 0;
  }
  bool s_lap_aware() const {
    return s_ != nullptr && s_->config().extra_inputs > 1;
  }
  uint64_t version() const { return version_; }
  uint64_t learner_step() const { return learner_step_; }
  uint64_t env_frames() const { return env_frames_; }

  const StateSpec& spec() const { return spec_; }

  // Q (or P) values of one state (spec().input_size() floats); Q is the
  // mean over q_networks(). REQUIRES: has_q() (has_p()). The result is
  // valid until the next call.
  const std::vector<float>& Q(const float* state);
  const std::vector<float>& P(const float* state);
  // S values of one state with time_left and lap_left (nn::TimeLeftFraction,
  // env::LapLeftFraction) in [0, 1], each ignored by a network that does not
  // take it. REQUIRES: has_s().
  const std::vector<float>& S(const float* state, float time_left,
                              float lap_left);

 private:
  StateSpec spec_;
  std::unique_ptr<nn::Network> q_;
  std::vector<std::unique_ptr<nn::Network>> q_members_;
  std::unique_ptr<nn::Network> p_;
  std::unique_ptr<nn::Network> s_;
  uint64_t version_ = 0;
  uint64_t learner_step_ = 0;
  uint64_t env_frames_ = 0;
  std::vector<float> out_;
};

// Index of the largest value (the first on ties). REQUIRES: non-empty.
int ArgMax(const std::vector<float>& values);

}  // namespace xgdrl::agent

#endif  // XGDRL_AGENT_POLICY_H_
