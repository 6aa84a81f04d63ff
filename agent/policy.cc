#include "agent/policy.h"

#include <algorithm>

#include "nn/io/proto_convert.h"
#include "proto/nn.pb.h"

namespace xgdrl::agent {
namespace {

StatusOr<std::unique_ptr<nn::Network>> ParseNetwork(const std::string& bytes,
                                                    const char* what,
                                                    const StateSpec& spec) {
  proto::NnWeights weights;
  if (!weights.ParseFromString(bytes)) {
    return DataLossError(std::string(what) + ": not a serialized NnWeights");
  }
  StatusOr<std::unique_ptr<nn::Network>> net = nn::NetworkFromProto(weights);
  if (!net.ok()) return net.status().WithContext(what);
  const nn::NetConfig& c = (*net)->config();
  if (c.in_channels != spec.frame_stack || c.in_size != spec.frame_size ||
      c.num_actions != spec.num_actions) {
    return FailedPreconditionError(std::string(what) + ": network " +
                                   c.ToString() + " does not take states of " +
                                   spec.ToString());
  }
  return net;
}

}  // namespace

LocalPolicy::LocalPolicy(const StateSpec& spec) : spec_(spec) {}

StatusOr<bool> LocalPolicy::Install(const proto::WeightsUpdate& update) {
  if (update.version() == version_) return false;
  XG_ASSIGN_OR_RETURN(
      std::unique_ptr<nn::Network> q,
      ParseNetwork(update.network(), "WeightsUpdate.network", spec_));
  std::vector<std::unique_ptr<nn::Network>> members;
  for (int i = 0; i < update.q_ensemble_size(); ++i) {
    const std::string what =
        "WeightsUpdate.q_ensemble[" + std::to_string(i) + "]";
    XG_ASSIGN_OR_RETURN(
        std::unique_ptr<nn::Network> member,
        ParseNetwork(update.q_ensemble(i), what.c_str(), spec_));
    if (member->config().extra_inputs > 0) {
      return InvalidArgumentError(what + ": a Q-network takes no side inputs");
    }
    members.push_back(std::move(member));
  }
  std::unique_ptr<nn::Network> p;
  if (!update.p_network().empty()) {
    XG_ASSIGN_OR_RETURN(
        p, ParseNetwork(update.p_network(), "WeightsUpdate.p_network", spec_));
  }
  if (q->config().extra_inputs > 0 ||
      (p != nullptr && p->config().extra_inputs > 0)) {
    return InvalidArgumentError(
        "WeightsUpdate: the Q- and P-networks take no side inputs");
  }
  std::unique_ptr<nn::Network> success;
  if (!update.p_success_network().empty()) {
    XG_ASSIGN_OR_RETURN(success,
                        ParseNetwork(update.p_success_network(),
                                     "WeightsUpdate.p_success_network", spec_));
    if (success->config().extra_inputs > 2) {
      return InvalidArgumentError(
          "WeightsUpdate.p_success_network takes " +
          std::to_string(success->config().extra_inputs) +
          " side inputs; at most 2 (the time and the lap left) are known");
    }
  }
  q_ = std::move(q);
  q_members_ = std::move(members);
  p_ = std::move(p);
  s_ = std::move(success);
  version_ = update.version();
  learner_step_ = update.learner_step();
  env_frames_ = update.env_frames();
  return true;
}

const std::vector<float>& LocalPolicy::Q(const float* state) {
  XG_CHECK(q_ != nullptr) << "no Q-network yet";
  auto out = q_->Forward(state, 1);
  out_.assign(out.data(), out.data() + spec_.num_actions);
  if (q_members_.empty()) return out_;
  for (const auto& member : q_members_) {
    auto q = member->Forward(state, 1);
    for (int a = 0; a < spec_.num_actions; ++a) out_[a] += q.data()[a];
  }
  const float n = static_cast<float>(1 + q_members_.size());
  for (float& v : out_) v /= n;
  return out_;
}

const std::vector<float>& LocalPolicy::P(const float* state) {
  XG_CHECK(p_ != nullptr) << "no P-network yet";
  auto out = p_->Forward(state, 1);
  out_.assign(out.data(), out.data() + spec_.num_actions);
  return out_;
}

const std::vector<float>& LocalPolicy::S(const float* state, float time_left,
                                         float lap_left) {
  XG_CHECK(s_ != nullptr) << "no success network yet";
  const float side[2] = {time_left, lap_left};
  auto out = s_->Forward(state, 1, s_time_aware() ? side : nullptr);
  out_.assign(out.data(), out.data() + spec_.num_actions);
  return out_;
}

int ArgMax(const std::vector<float>& values) {
  XG_CHECK(!values.empty());
  return static_cast<int>(std::max_element(values.begin(), values.end()) -
                          values.begin());
}

}  // namespace xgdrl::agent
