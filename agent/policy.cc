#include "agent/policy.h"

#include <algorithm>

#include "nn/io/proto_convert.h"
#include "proto/nn.pb.h"

namespace xgdrl::agent {
namespace {

StatusOr<std::unique_ptr<nn::Network>> ParseNetwork(const std::string& bytes,
                                                    const char* what,
                                                    int64_t input_size,
                                                    int num_actions) {
  proto::NnWeights weights;
  if (!weights.ParseFromString(bytes)) {
    return DataLossError(std::string(what) + ": not a serialized NnWeights");
  }
  StatusOr<std::unique_ptr<nn::Network>> net = nn::NetworkFromProto(weights);
  if (!net.ok()) return net.status().WithContext(what);
  if ((*net)->input_size() != input_size ||
      (*net)->num_actions() != num_actions) {
    return FailedPreconditionError(
        std::string(what) + ": network " + (*net)->config().ToString() +
        " does not take " + std::to_string(input_size) + " inputs and give " +
        std::to_string(num_actions) + " actions");
  }
  return net;
}

}  // namespace

LocalPolicy::LocalPolicy(int64_t input_size, int num_actions)
    : input_size_(input_size), num_actions_(num_actions) {}

StatusOr<bool> LocalPolicy::Install(const proto::WeightsUpdate& update) {
  if (update.version() == version_) return false;
  XG_ASSIGN_OR_RETURN(std::unique_ptr<nn::Network> q,
                      ParseNetwork(update.network(), "WeightsUpdate.network",
                                   input_size_, num_actions_));
  std::unique_ptr<nn::Network> p;
  if (!update.p_network().empty()) {
    XG_ASSIGN_OR_RETURN(
        p, ParseNetwork(update.p_network(), "WeightsUpdate.p_network",
                        input_size_, num_actions_));
  }
  if (q->config().extra_inputs > 0 ||
      (p != nullptr && p->config().extra_inputs > 0)) {
    return InvalidArgumentError(
        "WeightsUpdate: the Q- and P-networks take no side inputs");
  }
  std::unique_ptr<nn::Network> success;
  if (!update.p_success_network().empty()) {
    XG_ASSIGN_OR_RETURN(success, ParseNetwork(update.p_success_network(),
                                              "WeightsUpdate.p_success_network",
                                              input_size_, num_actions_));
    if (success->config().extra_inputs > 2) {
      return InvalidArgumentError(
          "WeightsUpdate.p_success_network takes " +
          std::to_string(success->config().extra_inputs) +
          " side inputs; at most 2 (the time and the lap left) are known");
    }
  }
  q_ = std::move(q);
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
  out_.assign(out.data(), out.data() + num_actions_);
  return out_;
}

const std::vector<float>& LocalPolicy::P(const float* state) {
  XG_CHECK(p_ != nullptr) << "no P-network yet";
  auto out = p_->Forward(state, 1);
  out_.assign(out.data(), out.data() + num_actions_);
  return out_;
}

const std::vector<float>& LocalPolicy::S(const float* state, float time_left,
                                         float lap_left) {
  XG_CHECK(s_ != nullptr) << "no success network yet";
  const float side[2] = {time_left, lap_left};
  auto out = s_->Forward(state, 1, s_time_aware() ? side : nullptr);
  out_.assign(out.data(), out.data() + num_actions_);
  return out_;
}

int ArgMax(const std::vector<float>& values) {
  XG_CHECK(!values.empty());
  return static_cast<int>(std::max_element(values.begin(), values.end()) -
                          values.begin());
}

}  // namespace xgdrl::agent
