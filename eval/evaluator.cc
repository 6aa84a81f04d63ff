#include "eval/evaluator.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <memory>
#include <random>
#include <thread>

#include "agent/agent_env.h"
#include "agent/policy.h"
#include "common/mutex.h"
#include "common/seed.h"
#include "env/action.h"
#include "env/car_racing_env.h"
#include "env/env_wrappers.h"
#include "explainer/episode_restore.h"
#include "explainer/explanation.h"
#include "explainer/ground_truth.h"
#include "explainer/state_input.h"
#include "nn/io/proto_convert.h"
#include "nn/net_config.h"
#include "proto/explain.pb.h"
#include "transport/config_loader.h"

namespace xgdrl::eval {
namespace {

// One scored state before the introspection pass (which needs every state
// in order, so it runs after the workers).
struct StateRecord {
  int episode = 0;
  int step = 0;
  double running_return = 0;
  std::vector<float> q;
  std::vector<float> p;             // empty without a P-network
  std::vector<float> s;             // empty without a success network
  std::vector<float> s_time_fixed;  // s with the time input at 1
  std::vector<float> s_reference;   // the reference success network
  int tiles_left_behind = 0;        // env::TilesLeftBehind of the state
  float lap_left = 0;               // env::LapLeftFraction of the state
  std::vector<explainer::ActionOutcome> outcomes;
};

struct Worker {
  std::unique_ptr<env::CarRacingEnv> env;
  std::unique_ptr<agent::LocalPolicy> policy;
  std::unique_ptr<nn::Network> reference;  // EvalOptions' reference S
};

Status ValidateOptions(const EvalOptions& o) {
  if (o.episodes < 1) return InvalidArgumentError("--episodes must be >= 1");
  if (o.workers < 1) return InvalidArgumentError("--workers must be >= 1");
  if (!(o.epsilon >= 0 && o.epsilon <= 1)) {
    return InvalidArgumentError("--epsilon must be in [0, 1]");
  }
  if (o.max_frames < 1 || o.max_frames > env::kMaxEpisodeSteps) {
    // The simulator's TimeLimit ends every episode at 1000 frames.
    return InvalidArgumentError("--max-frames must be in [1, 1000]");
  }
  if (o.calibration_episodes < 0 || o.calibration_episodes > o.episodes) {
    return InvalidArgumentError(
        "--calibration-episodes must be in [0, --episodes]");
  }
  if (o.calibration_interval < 1) {
    return InvalidArgumentError("--calibration-interval must be >= 1");
  }
  if (o.rollouts_per_action < 1) {
    return InvalidArgumentError("--rollouts must be >= 1");
  }
  if (!(o.calibration_epsilon >= 0 && o.calibration_epsilon <= 1)) {
    return InvalidArgumentError("--calibration-epsilon must be in [0, 1]");
  }
  if (o.horizon_steps < 0)
    return InvalidArgumentError("--horizon must be >= 0");
  return Status::Ok();
}

StatusOr<Worker> MakeWorker(const proto::RunConfig& config,
                            const proto::WeightsUpdate& weights,
                            const EvalOptions& options) {
  XG_RETURN_IF_ERROR(transport::ValidateEnvConfig(config));
  const StateSpec spec = transport::StateSpecOf(config);
  Worker w;
  XG_ASSIGN_OR_RETURN(w.env, agent::CreateEnv(spec));
  w.policy = std::make_unique<agent::LocalPolicy>(spec);
  StatusOr<bool> installed = w.policy->Install(weights);
  if (!installed.ok()) {
    return InvalidArgumentError(installed.status().message())
        .WithContext("checkpoint weights");
  }
  if (!options.reference_success_network.empty()) {
    proto::NnWeights ref;
    if (!ref.ParseFromString(options.reference_success_network)) {
      return InvalidArgumentError("the reference success network is corrupt");
    }
    XG_ASSIGN_OR_RETURN(w.reference, nn::NetworkFromProto(ref));
    const nn::NetConfig& c = w.reference->config();
    if (c.in_channels != spec.frame_stack || c.in_size != spec.frame_size ||
        c.num_actions != spec.num_actions || c.extra_inputs > 2) {
      return InvalidArgumentError("the reference success network (" +
                                  c.ToString() + ") does not take states of " +
                                  spec.ToString());
    }
  }
  return w;
}

Status RunEpisode(const proto::EnvConfig& env_config, const EvalOptions& o,
                  int episode, const StepObserver& observer, Worker* w,
                  EpisodeResult* result, std::vector<uint32_t>* actions) {
  agent::AgentEnv agent(w->env.get(), env_config);
  const uint64_t seed = o.seed_base + static_cast<uint64_t>(episode);
  XG_RETURN_IF_ERROR(agent.Reset(seed));
  std::mt19937_64 rng(DeriveSeed(
      o.seed_base, {kEpisodeStream, static_cast<uint64_t>(episode)}));
  const uint64_t num_actions = w->policy->spec().num_actions;
  std::vector<float> state(w->env->frames().size());
  agent::AgentStep step;
  actions->clear();
  while (true) {
    const double u = static_cast<double>(rng() >> 11) * 0x1.0p-53;
    int action;
    if (u < o.epsilon) {
      action = static_cast<int>(rng() % num_actions);
    } else {
      w->env->frames().WriteFloat(state.data());
      action = agent::ArgMax(w->policy->Q(state.data()));
    }
    if (observer) observer(episode, agent.agent_steps(), action, *w->env);
    XG_ASSIGN_OR_RETURN(step, agent.StepDiscrete(action));
    actions->push_back(static_cast<uint32_t>(action));
    if (step.done()) break;
  }
  result->episode = episode;
  result->seed = seed;
  result->episode_return = agent.episode_return();
  result->length = agent.agent_steps();
  result->env_frames = agent.env_frames();
  result->lap_finished = step.lap_finished;
  result->off_playfield = step.terminal && !step.lap_finished;
  result->tiles_visited = w->env->sim().tiles_visited();
  result->tiles_total = w->env->sim().tiles_total();
  result->action_counts.assign(num_actions, 0);
  result->braking_steps = 0;
  for (uint32_t a : *actions) {
    ++result->action_counts[a];
    if (agent.actions().Brakes(static_cast<int>(a))) ++result->braking_steps;
  }
  result->missed_tiles.clear();
  for (int i = 0; i < result->tiles_total; ++i) {
    if (!w->env->sim().tile_visited(i)) result->missed_tiles.push_back(i);
  }
  return Status::Ok();
}

// Restores the states of one finished episode and runs the rollouts.
Status ScoreEpisodeStates(const proto::EnvConfig& env_config,
                          const EvalOptions& o, int episode,
                          const std::vector<uint32_t>& actions, Worker* w,
                          std::vector<StateRecord>* records,
                          uint64_t* rollout_steps) {
  explainer::SnapshotLimits limits;
  limits.state = w->policy->spec();
  for (size_t t = o.calibration_interval; t < actions.size();
       t += o.calibration_interval) {
    proto::EpisodeSnapshot snapshot;
    snapshot.set_track_seed(o.seed_base + static_cast<uint64_t>(episode));
    for (size_t k = 0; k < t; ++k) snapshot.add_actions(actions[k]);
    *snapshot.mutable_env() = env_config;
    XG_ASSIGN_OR_RETURN(
        explainer::RestoredEpisode restored,
        explainer::RestoredEpisode::Restore(snapshot, limits, w->env.get()));
    StateRecord r;
    r.episode = episode;
    r.step = static_cast<int>(t);
    r.running_return = restored.running_return();
    r.tiles_left_behind = env::TilesLeftBehind(w->env->sim());
    r.lap_left = env::LapLeftFraction(w->env->sim());
    const std::vector<float> input =
        explainer::ToNetworkInput(restored.pixels());
    r.q = w->policy->Q(input.data());
    if (w->policy->has_p()) r.p = w->policy->P(input.data());
    const float time_left =
        nn::TimeLeftFraction(static_cast<uint32_t>(t), env_config.frame_skip(),
                             env_config.max_frames());
    if (w->policy->has_s()) {
      r.s = w->policy->S(input.data(), time_left, r.lap_left);
      if (w->policy->s_time_aware()) {
        r.s_time_fixed = w->policy->S(input.data(), 1.0f, r.lap_left);
      }
    }
    if (w->reference != nullptr) {
      const float side[2] = {time_left, r.lap_left};
      const auto out = w->reference->Forward(
          input.data(), 1,
          w->reference->config().extra_inputs > 0 ? side : nullptr);
      r.s_reference.assign(out.data(), out.data() + out.size());
    }

    explainer::GroundTruthOptions gt;
    gt.rollouts_per_action = o.rollouts_per_action;
    gt.seed = DeriveSeed(
        o.seed_base, {kGroundTruthStream, static_cast<uint64_t>(episode), t});
    gt.epsilon = o.calibration_epsilon;
    gt.horizon_steps = o.horizon_steps;
    gt.max_agent_steps = o.max_rollout_agent_steps;
    gt.state = w->policy->spec();
    if (o.calibration_greedy_only) gt.first_actions = {agent::ArgMax(r.q)};
    XG_ASSIGN_OR_RETURN(
        explainer::GroundTruthResult result,
        explainer::RunGroundTruth(&restored, w->policy.get(), gt));
    r.outcomes = std::move(result.actions);
    *rollout_steps += result.agent_steps;
    records->push_back(std::move(r));
  }
  return Status::Ok();
}

// The introspection pass in (episode, step) order through the explainer's
// own BuildExplanation, so the normalisation window is the served one;
// `actions` names the actions.
StatusOr<std::vector<CalibrationSample>> BuildSamples(
    const proto::RunConfig& config, const env::DiscreteActionSet& actions,
    const std::vector<std::vector<StateRecord>>& per_episode) {
  const proto::ExplainerConfig& ec = config.explainer();
  explainer::RollingMinMax window(
      ec.normalization_window() > 0 ? ec.normalization_window() : 256);
  std::vector<CalibrationSample> samples;
  for (const std::vector<StateRecord>& records : per_episode) {
    for (const StateRecord& r : records) {
      explainer::ExplainInputs in;
      in.question = proto::WHY;
      in.q = r.q;
      in.p = r.p;
      in.goal.value = ec.fixed_goal_reward() > 0 ? ec.fixed_goal_reward()
                                                 : r.running_return;
      in.goal.source = ec.fixed_goal_reward() > 0 ? "fixed" : "running return";
      in.sigma = ec.sigma();
      in.actions = &actions;
      XG_ASSIGN_OR_RETURN(proto::Explanation e,
                          explainer::BuildExplanation(in, &window));
      for (const explainer::ActionOutcome& o : r.outcomes) {
        const proto::ActionExplanation& a = e.actions(o.action);
        CalibrationSample s;
        s.episode = r.episode;
        s.step = r.step;
        s.action = o.action;
        s.greedy = static_cast<uint32_t>(o.action) == e.greedy_action();
        s.q = a.q();
        s.running_return = in.goal.value;
        if (!r.p.empty()) s.p_learning = a.p_learning();
        s.tiles_left_behind = r.tiles_left_behind;
        s.lap_left = r.lap_left;
        if (!r.s.empty()) s.p_success = r.s[o.action];
        if (!r.s_time_fixed.empty()) {
          s.p_success_time_fixed = r.s_time_fixed[o.action];
        }
        if (!r.s_reference.empty()) {
          s.p_success_reference = r.s_reference[o.action];
        }
        s.p_introspection_raw = a.p_introspection_raw();
        s.p_introspection_rectified = a.p_introspection_rectified();
        s.p_introspection_normalized = a.p_introspection_normalized();
        s.introspection_defined = a.introspection_defined();
        s.rollouts = o.rollouts;
        s.rollouts_finished = o.lap_finished;
        const explainer::WilsonInterval ci =
            explainer::Wilson(o.lap_finished, o.rollouts);
        s.wilson_low = ci.low;
        s.wilson_high = ci.high;
        samples.push_back(s);
      }
    }
  }
  return samples;
}

MethodScore Score(const std::string& method, const std::vector<double>& p,
                  const std::vector<double>& y) {
  MethodScore m;
  m.method = method;
  m.n = static_cast<int>(p.size());
  m.brier = BrierScore(p, y);
  m.ece = ExpectedCalibrationError(p, y, 10);
  m.pearson = PearsonCorrelation(p, y);
  m.spearman = SpearmanCorrelation(p, y);
  m.reliability = ReliabilityBins(p, y, 10);
  return m;
}

}  // namespace

proto::EnvConfig EvalEnvConfig(const proto::EnvConfig& training,
                               uint32_t max_frames) {
  proto::EnvConfig e = training;
  e.set_protocol(proto::EnvConfig::GYMNASIUM);
  e.set_max_frames(max_frames);
  e.set_gas_reward_scale(1);
  e.set_negative_streak_limit(0);
  e.set_negative_streak_after_steps(0);
  e.set_end_on_negative_return(false);
  return e;
}

StatusOr<EvalResult> RunEvaluation(const proto::RunConfig& config,
                                   const proto::WeightsUpdate& weights,
                                   const EvalOptions& options,
                                   const ProgressFn& progress,
                                   const StepObserver& observer) {
  XG_RETURN_IF_ERROR(ValidateOptions(options));
  const proto::EnvConfig env_config =
      EvalEnvConfig(config.env(), options.max_frames);
  XG_ASSIGN_OR_RETURN(const env::DiscreteActionSet actions,
                      agent::ActionSetOf(env_config));
  const auto start = std::chrono::steady_clock::now();
  const int n = options.episodes;
  EvalResult out;
  out.episodes.resize(n);
  std::vector<std::vector<StateRecord>> records(n);
  std::vector<Status> errors(n, Status::Ok());
  std::vector<uint64_t> rollout_steps(n, 0);
  std::atomic<int> next{0};
  std::atomic<bool> failed{false};
  Status setup_error = Status::Ok();
  Mutex mu;  // guards done, setup_error and the progress callback
  int done = 0;

  auto work = [&]() {
    StatusOr<Worker> worker = MakeWorker(config, weights, options);
    if (!worker.ok()) {
      MutexLock lock(&mu);
      if (setup_error.ok()) setup_error = worker.status();
      failed = true;
      return;
    }
    std::vector<uint32_t> actions;
    while (!failed) {
      const int i = next.fetch_add(1);
      if (i >= n) break;
      Status s = RunEpisode(env_config, options, i, observer, &*worker,
                            &out.episodes[i], &actions);
      if (s.ok() && i < options.calibration_episodes) {
        s = ScoreEpisodeStates(env_config, options, i, actions, &*worker,
                               &records[i], &rollout_steps[i]);
      }
      if (!s.ok()) {
        errors[i] = s.WithContext("episode " + std::to_string(i));
        failed = true;
        break;
      }
      MutexLock lock(&mu);
      ++done;
      if (progress) progress(done, n);
    }
  };
  std::vector<std::thread> threads;
  const int workers = std::min(options.workers, n);
  for (int t = 1; t < workers; ++t) threads.emplace_back(work);
  work();
  for (std::thread& t : threads) t.join();

  XG_RETURN_IF_ERROR(setup_error);
  for (const Status& s : errors) XG_RETURN_IF_ERROR(s);
  XG_ASSIGN_OR_RETURN(out.calibration, BuildSamples(config, actions, records));
  for (uint64_t s : rollout_steps) out.rollout_agent_steps += s;
  out.wall_time_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start)
          .count();
  return out;
}

std::vector<
    std::pair<std::string, std::pair<std::vector<double>, std::vector<double>>>>
MethodPairs(const std::vector<CalibrationSample>& samples, bool greedy_only) {
  std::vector<double> y, success, success_y, fixed, fixed_y, reference,
      reference_y, learning, learning_y, rectified, normalized;
  for (const CalibrationSample& s : samples) {
    if (greedy_only && !s.greedy) continue;
    y.push_back(s.p_monte_carlo());
    rectified.push_back(s.p_introspection_rectified);
    normalized.push_back(s.p_introspection_normalized);
    if (s.p_learning.has_value()) {
      learning.push_back(*s.p_learning);
      learning_y.push_back(s.p_monte_carlo());
    }
    if (s.p_success.has_value()) {
      success.push_back(*s.p_success);
      success_y.push_back(s.p_monte_carlo());
    }
    if (s.p_success_time_fixed.has_value()) {
      fixed.push_back(*s.p_success_time_fixed);
      fixed_y.push_back(s.p_monte_carlo());
    }
    if (s.p_success_reference.has_value()) {
      reference.push_back(*s.p_success_reference);
      reference_y.push_back(s.p_monte_carlo());
    }
  }
  std::vector<std::pair<std::string,
                        std::pair<std::vector<double>, std::vector<double>>>>
      out;
  if (!success.empty()) {
    out.push_back({explainer::kMethodSuccess, {success, success_y}});
  }
  if (!fixed.empty()) {
    out.push_back({kMethodSuccessTimeFixed, {fixed, fixed_y}});
  }
  if (!reference.empty()) {
    out.push_back({kMethodSuccessReference, {reference, reference_y}});
  }
  if (!learning.empty()) {
    out.push_back({explainer::kMethodLearning, {learning, learning_y}});
  }
  out.push_back({explainer::kMethodRectified, {rectified, y}});
  out.push_back({explainer::kMethodNormalized, {normalized, y}});
  return out;
}

std::vector<MethodScore> ScoreCalibration(
    const std::vector<CalibrationSample>& samples, bool greedy_only,
    const explainer::CalibrationSet* calibration) {
  std::vector<MethodScore> scores;
  const auto all = MethodPairs(samples, greedy_only);
  // The reference: a constant at the observed base rate (its Brier score is
  // the variance of the targets).
  const std::vector<double>& y = all.back().second.second;
  if (!y.empty()) {
    double mean = 0;
    for (double v : y) mean += v;
    mean /= y.size();
    scores.push_back(
        Score("base_rate", std::vector<double>(y.size(), mean), y));
  }
  for (const auto& [method, pairs] : all) {
    if (pairs.first.empty()) continue;
    scores.push_back(Score(method, pairs.first, pairs.second));
    if (calibration != nullptr && calibration->has(method)) {
      std::vector<double> mapped;
      for (double x : pairs.first) {
        mapped.push_back(calibration->Apply(method, x).value());
      }
      scores.push_back(Score(method + "_calibrated", mapped, pairs.second));
    }
  }
  return scores;
}

Status FitCalibration(const std::vector<CalibrationSample>& samples,
                      bool greedy_only, int platt_below,
                      proto::CalibrationFile* file) {
  file->set_format_version(explainer::kCalibrationFormatVersion);
  file->clear_methods();
  for (const auto& [method, pairs] : MethodPairs(samples, greedy_only)) {
    if (pairs.first.empty() || method == kMethodSuccessTimeFixed) continue;
    const bool platt = static_cast<int>(pairs.first.size()) < platt_below;
    XG_ASSIGN_OR_RETURN(
        proto::MethodCalibration map,
        platt ? explainer::FitPlatt(method, pairs.first, pairs.second)
              : explainer::FitIsotonic(method, pairs.first, pairs.second));
    *file->add_methods() = std::move(map);
  }
  if (file->methods_size() == 0) {
    return FailedPreconditionError("no calibration pairs to fit");
  }
  return Status::Ok();
}

}  // namespace xgdrl::eval
