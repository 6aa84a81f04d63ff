#include "learner/update_core.h"

#include <cmath>

#include "common/seed.h"
#include "nn/loss.h"
#include "nn/net_config.h"
#include "transport/config_loader.h"

namespace xgdrl::learner {
namespace {

// Seed streams of the learner's networks (DeriveSeed ids).
constexpr uint64_t kLearnerStream = 0x4c52;  // "LR"
constexpr uint64_t kQNetwork = 0;
constexpr uint64_t kPNetwork = 1;
constexpr uint64_t kSNetwork = 2;

StatusOr<nn::LossKind> LossOrDefault(const std::string& name,
                                     const char* field) {
  if (name.empty()) return nn::LossKind::kMse;
  StatusOr<nn::LossKind> kind = nn::ParseLossKind(name);
  if (!kind.ok()) return kind.status().WithContext(field);
  return kind;
}

}  // namespace

nn::NetConfig NetConfigFor(proto::NetworkChoice choice,
                           const proto::RunConfig& run) {
  nn::NetConfig c = nn::PaperQConfig();
  if (choice == proto::NATURE_NET) {
    c = nn::NatureQConfig();
  } else if (choice == proto::NIPS_NET) {
    c.convs = {{16, 8, 4, false}, {32, 4, 2, false}};
    c.hidden = 256;
  }
  const StateSpec spec = transport::StateSpecOf(run);
  c.in_channels = spec.frame_stack;
  c.in_size = spec.frame_size;
  c.num_actions = spec.num_actions;
  return c;
}

StatusOr<CoreConfig> CoreConfigFromRunConfig(const proto::RunConfig& run) {
  const proto::LearnerConfig& l = run.learner();
  const proto::SuccessPConfig& sp = l.success_p();
  CoreConfig c;
  c.q_net = NetConfigFor(l.q_network(), run);
  c.q_net.dueling = l.dueling();
  c.p_net = NetConfigFor(l.p_network(), run);
  c.p_net.head = nn::HeadKind::kSigmoid;
  c.s_net = NetConfigFor(sp.network() != proto::NETWORK_CHOICE_UNSPECIFIED
                             ? sp.network()
                             : l.p_network(),
                         run);
  c.s_net.head = nn::HeadKind::kSigmoid;
  c.s_net.extra_inputs = sp.time_input() ? (sp.lap_input() ? 2 : 1) : 0;
  c.s_net.extras_to_head = sp.side_inputs_to_head();
  XG_RETURN_IF_ERROR(nn::ValidateNetConfig(c.q_net));
  XG_RETURN_IF_ERROR(nn::ValidateNetConfig(c.p_net));
  XG_RETURN_IF_ERROR(nn::ValidateNetConfig(c.s_net));
  XG_ASSIGN_OR_RETURN(c.q_trainer.loss.kind,
                      LossOrDefault(l.q_loss(), "learner.q_loss"));
  XG_ASSIGN_OR_RETURN(c.p_trainer.loss.kind,
                      LossOrDefault(l.p_loss(), "learner.p_loss"));
  if (sp.loss().empty()) {
    c.s_trainer.loss.kind = nn::LossKind::kBinaryCrossEntropy;
  } else {
    XG_ASSIGN_OR_RETURN(c.s_trainer.loss.kind,
                        LossOrDefault(sp.loss(), "learner.success_p.loss"));
  }
  if (c.q_trainer.loss.kind == nn::LossKind::kBinaryCrossEntropy) {
    return InvalidArgumentError("learner.q_loss: bce needs a sigmoid head");
  }
  for (nn::TrainerConfig* t : {&c.q_trainer, &c.p_trainer, &c.s_trainer}) {
    t->adam.learning_rate = l.learning_rate();
    if (l.adam_epsilon() > 0) t->adam.epsilon = l.adam_epsilon();
    t->minibatch_size = static_cast<int>(l.minibatch_size());
  }
  c.gamma = static_cast<float>(l.gamma());
  c.gamma_p = static_cast<float>(l.gamma_p());
  c.gamma_s = sp.gamma() > 0 ? static_cast<float>(sp.gamma()) : 1.0f;
  c.s_policy_epsilon = static_cast<float>(sp.policy_epsilon());
  c.double_dqn = l.double_dqn();
  c.p_mode = l.p_target_mode() == proto::LearnerConfig::P_SUCCESS
                 ? PTargetMode::kSuccess
                 : PTargetMode::kPaper;
  c.train_p = l.train_p();
  c.train_s = sp.train();
  c.frame_skip = run.env().frame_skip();
  c.max_frames = run.env().max_frames();
  c.seed = run.seed();
  return c;
}

StatusOr<std::unique_ptr<UpdateCore>> UpdateCore::Create(
    const CoreConfig& config, nn::ThreadPool* pool) {
  std::unique_ptr<UpdateCore> core(new UpdateCore(config));
  const uint64_t q_seed = DeriveSeed(config.seed, {kLearnerStream, kQNetwork});
  XG_ASSIGN_OR_RETURN(core->q_, nn::Network::Create(config.q_net, q_seed));
  XG_ASSIGN_OR_RETURN(core->q_target_,
                      nn::Network::Create(config.q_net, q_seed));
  core->q_trainer_ =
      std::make_unique<nn::Trainer>(core->q_.get(), config.q_trainer);
  if (config.train_p) {
    const uint64_t p_seed =
        DeriveSeed(config.seed, {kLearnerStream, kPNetwork});
    XG_ASSIGN_OR_RETURN(core->p_, nn::Network::Create(config.p_net, p_seed));
    XG_ASSIGN_OR_RETURN(core->p_target_,
                        nn::Network::Create(config.p_net, p_seed));
    core->p_trainer_ =
        std::make_unique<nn::Trainer>(core->p_.get(), config.p_trainer);
  }
  if (config.train_s) {
    const uint64_t s_seed =
        DeriveSeed(config.seed, {kLearnerStream, kSNetwork});
    XG_ASSIGN_OR_RETURN(core->s_, nn::Network::Create(config.s_net, s_seed));
    XG_ASSIGN_OR_RETURN(core->s_target_,
                        nn::Network::Create(config.s_net, s_seed));
    core->s_trainer_ =
        std::make_unique<nn::Trainer>(core->s_.get(), config.s_trainer);
  }
  if ((config.train_p || config.train_s) && pool != nullptr &&
      pool->num_threads() >= 2) {
    core->qp_pool_ = pool;  // the networks stay single-threaded
  } else {
    for (nn::Network* net :
         {core->q_.get(), core->q_target_.get(), core->p_.get(),
          core->p_target_.get(), core->s_.get(), core->s_target_.get()}) {
      if (net != nullptr) net->set_thread_pool(pool);
    }
  }
  return core;
}

void UpdateCore::CopyTargets() {
  q_target_->CopyParamsFrom(*q_);
  if (has_p()) p_target_->CopyParamsFrom(*p_);
  if (has_s()) s_target_->CopyParamsFrom(*s_);
}

void UpdateCore::SoftUpdateTargets(float tau) {
  q_target_->SoftUpdateFrom(*q_, tau);
  if (has_p()) p_target_->SoftUpdateFrom(*p_, tau);
  if (has_s()) s_target_->SoftUpdateFrom(*s_, tau);
}

void UpdateCore::SetLearningRate(double learning_rate) {
  q_trainer_->adam().set_learning_rate(learning_rate);
  if (has_p()) p_trainer_->adam().set_learning_rate(learning_rate);
  if (has_s()) s_trainer_->adam().set_learning_rate(learning_rate);
}

Status UpdateCore::SideInputs(const DecodedBatch& batch, int begin, int count) {
  const BatchScalars& b = batch.scalars;
  time_now_.resize(count);
  time_next_.resize(count);
  for (int i = 0; i < count; ++i) {
    const uint32_t step = b.steps[begin + i];
    time_now_[i] =
        nn::TimeLeftFraction(step, config_.frame_skip, config_.max_frames);
    time_next_[i] =
        nn::TimeLeftFraction(step + b.bootstrap_steps[begin + i],
                             config_.frame_skip, config_.max_frames);
  }
  if (!has_s() || config_.s_net.extra_inputs < 2) return Status::Ok();
  side_now_.resize(2 * static_cast<size_t>(count));
  side_next_.resize(2 * static_cast<size_t>(count));
  for (int i = 0; i < count; ++i) {
    const float lap = b.lap_left[begin + i];
    const float next_lap = b.next_lap_left[begin + i];
    if (lap < 0 || next_lap < 0) {
      return FailedPreconditionError(
          "learner.success_p.lap_input: a sampled transition has no lap_left "
          "(sent by an actor that does not report it)");
    }
    side_now_[2 * i] = time_now_[i];
    side_now_[2 * i + 1] = lap;
    side_next_[2 * i] = time_next_[i];
    side_next_[2 * i + 1] = next_lap;
  }
  return Status::Ok();
}

const float* UpdateCore::SideNow() const {
  const int e = config_.s_net.extra_inputs;
  return e == 0 ? nullptr : e == 1 ? time_now_.data() : side_now_.data();
}

const float* UpdateCore::SideNext() const {
  const int e = config_.s_net.extra_inputs;
  return e == 0 ? nullptr : e == 1 ? time_next_.data() : side_next_.data();
}

StatusOr<UpdateCore::Result> UpdateCore::Step(const DecodedBatch& batch,
                                              int q_count, int p_begin,
                                              int p_count,
                                              std::vector<float>* td_errors) {
  const int n = batch.scalars.n();
  const bool has_ps = has_p() || has_s();
  if (q_count < 1 || q_count > n ||
      (has_ps && (p_count < 1 || p_begin < 0 || p_begin + p_count > n))) {
    return InvalidArgumentError("batch of " + std::to_string(n) +
                                " items is too small for the update");
  }
  const int64_t in = q_->input_size();
  if (static_cast<int64_t>(batch.states.size()) < int64_t{n} * in ||
      static_cast<int64_t>(batch.next_states.size()) < int64_t{n} * in) {
    return InvalidArgumentError("batch states do not match the network input");
  }
  // The explained policy's greedy action at s' (online Q before this
  // update), for success targets; computed here so that the concurrent Q
  // update cannot change it.
  policy_greedy_is_q_ = false;
  if (has_s() || (has_p() && config_.p_mode == PTargetMode::kSuccess)) {
    const uint8_t* next = batch.next_states.data() + int64_t{p_begin} * in;
    ArgmaxPerColumn(q_->ForwardBytes(next, p_count), &policy_greedy_);
    policy_greedy_is_q_ = p_begin == 0 && p_count == q_count;
  }
  if (has_s() || (has_p() && config_.p_mode == PTargetMode::kSuccess)) {
    XG_RETURN_IF_ERROR(SideInputs(batch, p_begin, p_count));
  }
  auto step_ps = [&](Result* r) -> Status {
    if (has_p()) XG_RETURN_IF_ERROR(StepP(batch, p_begin, p_count, r));
    if (has_s()) XG_RETURN_IF_ERROR(StepS(batch, p_begin, p_count, r));
    return Status::Ok();
  };
  Result result;
  if (qp_pool_ == nullptr) {
    XG_RETURN_IF_ERROR(StepQ(batch, q_count, &result));
    if (has_ps) XG_RETURN_IF_ERROR(step_ps(&result));
  } else {
    Status q_status, p_status;
    qp_pool_->ParallelRange(2, [&](int begin, int end, int /*thread*/) {
      for (int part = begin; part < end; ++part) {
        if (part == 0) {
          q_status = StepQ(batch, q_count, &result);
        } else {
          p_status = step_ps(&result);
        }
      }
    });
    XG_RETURN_IF_ERROR(q_status);
    XG_RETURN_IF_ERROR(p_status);
  }
  if (td_errors != nullptr) *td_errors = td_;
  return result;
}

// Writes only Q's members and result->q_loss / mean_abs_td (StepP touches
// disjoint ones), so the two may run on different threads.
Status UpdateCore::StepQ(const DecodedBatch& batch, int q_count,
                         Result* result) {
  const ScalarsView qv = MakeView(batch.scalars, 0, q_count);
  const uint8_t* q_next = batch.next_states.data();
  const std::vector<int32_t>* greedy = nullptr;
  if (config_.double_dqn) {
    if (policy_greedy_is_q_) {
      greedy = &policy_greedy_;  // the same online argmax, computed before
    } else {
      ArgmaxPerColumn(q_->ForwardBytes(q_next, q_count), &greedy_);
      greedy = &greedy_;
    }
  }
  ComputeQTargets(qv, config_.gamma, q_target_->ForwardBytes(q_next, q_count),
                  greedy, &q_targets_);
  nn::TrainBatch qb;
  qb.state_bytes = batch.states.data();
  qb.actions = qv.actions;
  qb.targets = q_targets_.data();
  qb.weights = qv.importance_weights;
  qb.n = q_count;
  td_.resize(q_count);
  XG_ASSIGN_OR_RETURN(result->q_loss, q_trainer_->Step(qb, td_.data()));
  double abs_sum = 0;
  for (float e : td_) abs_sum += std::fabs(e);
  result->mean_abs_td = static_cast<float>(abs_sum / q_count);
  return Status::Ok();
}

Status UpdateCore::StepP(const DecodedBatch& batch, int p_begin, int p_count,
                         Result* result) {
  const int64_t in = p_->input_size();
  const ScalarsView pv = MakeView(batch.scalars, p_begin, p_count);
  const uint8_t* p_states = batch.states.data() + int64_t{p_begin} * in;
  const uint8_t* p_next = batch.next_states.data() + int64_t{p_begin} * in;
  ExplainedPolicy policy;
  if (config_.p_mode == PTargetMode::kSuccess) {
    policy = {&policy_greedy_, config_.s_policy_epsilon, time_next_.data()};
  }
  ComputePTargets(pv, config_.p_mode, config_.gamma_p,
                  p_target_->ForwardBytes(p_next, p_count), policy,
                  &p_targets_);
  nn::TrainBatch pb;
  pb.state_bytes = p_states;
  pb.actions = pv.actions;
  pb.targets = p_targets_.data();
  pb.weights = pv.importance_weights;
  pb.n = p_count;
  XG_ASSIGN_OR_RETURN(result->p_loss, p_trainer_->Step(pb, nullptr));
  return Status::Ok();
}

Status UpdateCore::StepS(const DecodedBatch& batch, int p_begin, int p_count,
                         Result* result) {
  const int64_t in = s_->input_size();
  const ScalarsView sv = MakeView(batch.scalars, p_begin, p_count);
  const uint8_t* s_states = batch.states.data() + int64_t{p_begin} * in;
  const uint8_t* s_next = batch.next_states.data() + int64_t{p_begin} * in;
  ComputePTargets(
      sv, PTargetMode::kSuccess, config_.gamma_s,
      s_target_->ForwardBytes(s_next, p_count, SideNext()),
      {&policy_greedy_, config_.s_policy_epsilon, time_next_.data()},
      &s_targets_);
  nn::TrainBatch sb;
  sb.state_bytes = s_states;
  sb.actions = sv.actions;
  sb.targets = s_targets_.data();
  sb.weights = sv.importance_weights;
  sb.extras = SideNow();
  sb.n = p_count;
  XG_ASSIGN_OR_RETURN(result->s_loss, s_trainer_->Step(sb, nullptr));
  return Status::Ok();
}

}  // namespace xgdrl::learner
