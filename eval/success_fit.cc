#include "eval/success_fit.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <numeric>
#include <random>

#include "common/seed.h"
#include "env/env_wrappers.h"
#include "eval/checkpoint_weights.h"
#include "eval/evaluator.h"
#include "nn/io/learner_checkpoint_file.h"
#include "nn/io/proto_convert.h"
#include "nn/loss.h"
#include "nn/net_config.h"
#include "nn/trainer.h"

namespace xgdrl::eval {
namespace {

constexpr uint64_t kShuffleStream = 0x5F17;
constexpr int kEvalBatch = 256;

double Seconds(std::chrono::steady_clock::time_point since) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - since)
      .count();
}

Status ValidateOptions(const SuccessFitOptions& o) {
  if (o.episodes < 1) return InvalidArgumentError("--episodes must be >= 1");
  if (o.workers < 1) return InvalidArgumentError("--workers must be >= 1");
  if (o.stride < 1) return InvalidArgumentError("--stride must be >= 1");
  if (o.epochs < 0) return InvalidArgumentError("--epochs must be >= 0");
  if (o.minibatch < 1) return InvalidArgumentError("--minibatch must be >= 1");
  if (!(o.learning_rate > 0 && std::isfinite(o.learning_rate))) {
    return InvalidArgumentError("--learning-rate must be positive");
  }
  if (!(o.holdout_fraction >= 0 && o.holdout_fraction < 1)) {
    return InvalidArgumentError("--holdout-fraction must be in [0, 1)");
  }
  if (!(o.policy_epsilon >= 0 && o.policy_epsilon <= 1)) {
    return InvalidArgumentError("--epsilon must be in [0, 1]");
  }
  return Status::Ok();
}

// Copies the example rows `rows` into float network inputs.
void FillBatch(const SuccessExamples& ex, const std::vector<int>& rows,
               std::vector<float>* states, std::vector<float>* extras,
               std::vector<int32_t>* actions, std::vector<float>* labels) {
  const size_t n = rows.size();
  states->resize(n * ex.state_size);
  extras->resize(n * ex.extra_inputs);
  actions->resize(n);
  labels->resize(n);
  for (size_t i = 0; i < n; ++i) {
    const size_t r = static_cast<size_t>(rows[i]);
    const uint8_t* px = &ex.pixels[r * ex.state_size];
    float* dst = &(*states)[i * ex.state_size];
    for (int k = 0; k < ex.state_size; ++k) dst[k] = px[k] * (1.0f / 255.0f);
    for (int k = 0; k < ex.extra_inputs; ++k) {
      (*extras)[i * ex.extra_inputs + k] = ex.extras[r * ex.extra_inputs + k];
    }
    (*actions)[i] = ex.actions[r];
    (*labels)[i] = ex.labels[r];
  }
}

// Mean BCE and Brier of the network's P(taken action) over `rows`.
EpochScore ScoreRows(const SuccessExamples& ex, const std::vector<int>& rows,
                     nn::Network* net) {
  EpochScore s;
  if (rows.empty()) return s;
  std::vector<float> states, extras, labels;
  std::vector<int32_t> actions;
  double bce = 0, brier = 0;
  for (size_t begin = 0; begin < rows.size(); begin += kEvalBatch) {
    const std::vector<int> chunk(
        rows.begin() + begin,
        rows.begin() + std::min(rows.size(), begin + kEvalBatch));
    FillBatch(ex, chunk, &states, &extras, &actions, &labels);
    const auto out =
        net->Forward(states.data(), static_cast<int>(chunk.size()),
                     ex.extra_inputs > 0 ? extras.data() : nullptr);
    for (size_t i = 0; i < chunk.size(); ++i) {
      const double p = std::clamp<double>(out(actions[i], i), nn::kBceClip,
                                          1 - nn::kBceClip);
      const double y = labels[i];
      bce -= y * std::log(p) + (1 - y) * std::log(1 - p);
      brier += (p - y) * (p - y);
    }
  }
  s.holdout_bce = bce / rows.size();
  s.holdout_brier = brier / rows.size();
  return s;
}

}  // namespace

StatusOr<SuccessExamples> CollectSuccessExamples(
    const proto::RunConfig& config, const proto::WeightsUpdate& weights,
    int extra_inputs, const SuccessFitOptions& options) {
  XG_RETURN_IF_ERROR(ValidateOptions(options));
  if (extra_inputs < 0 || extra_inputs > 2) {
    return InvalidArgumentError("a success network takes 0 to 2 side inputs");
  }
  EvalOptions eo;
  eo.episodes = options.episodes;
  eo.seed_base = options.seed_base;
  eo.epsilon = options.policy_epsilon;
  eo.workers = options.workers;
  eo.max_frames = options.max_frames;
  const proto::EnvConfig env_config =
      EvalEnvConfig(config.env(), options.max_frames);
  const int state_size = static_cast<int>(env_config.frame_stack()) *
                         env_config.frame_size() * env_config.frame_size();
  // One buffer per episode, filled by the episode's worker alone.
  std::vector<SuccessExamples> per_episode(options.episodes);
  auto observe = [&](int episode, int step, int action,
                     const env::CarRacingEnv& env) {
    if (step % options.stride != 0) return;
    SuccessExamples& e = per_episode[episode];
    const size_t row = e.actions.size();
    e.pixels.resize((row + 1) * state_size);
    env.frames().WriteUint8(&e.pixels[row * state_size]);
    const float side[2] = {
        nn::TimeLeftFraction(static_cast<uint32_t>(step),
                             env_config.frame_skip(), env_config.max_frames()),
        env::LapLeftFraction(env.sim())};
    e.extras.insert(e.extras.end(), side, side + extra_inputs);
    e.actions.push_back(action);
    e.episodes.push_back(episode);
  };
  XG_ASSIGN_OR_RETURN(const EvalResult result,
                      RunEvaluation(config, weights, eo, nullptr, observe));
  SuccessExamples all;
  all.state_size = state_size;
  all.extra_inputs = extra_inputs;
  for (const EpisodeResult& e : result.episodes) all.laps += e.lap_finished;
  size_t rows = 0;
  for (const SuccessExamples& e : per_episode) rows += e.actions.size();
  all.pixels.reserve(rows * state_size);  // the states are most of the memory
  for (int i = 0; i < options.episodes; ++i) {
    SuccessExamples& e = per_episode[i];
    const float label = result.episodes[i].lap_finished ? 1.0f : 0.0f;
    all.pixels.insert(all.pixels.end(), e.pixels.begin(), e.pixels.end());
    all.extras.insert(all.extras.end(), e.extras.begin(), e.extras.end());
    all.actions.insert(all.actions.end(), e.actions.begin(), e.actions.end());
    all.episodes.insert(all.episodes.end(), e.episodes.begin(),
                        e.episodes.end());
    all.labels.insert(all.labels.end(), e.actions.size(), label);
    e = SuccessExamples();  // release as we go: the states are large
  }
  return all;
}

Status TrainSuccessNetwork(const SuccessExamples& ex,
                           const SuccessFitOptions& options, nn::Network* net,
                           SuccessFitReport* report) {
  XG_RETURN_IF_ERROR(ValidateOptions(options));
  const size_t n = static_cast<size_t>(ex.size());
  if (ex.pixels.size() != n * ex.state_size ||
      ex.extras.size() != n * ex.extra_inputs || ex.labels.size() != n ||
      ex.episodes.size() != n) {
    return InvalidArgumentError("success examples of mismatched sizes");
  }
  if (net->input_size() != ex.state_size ||
      net->config().extra_inputs != ex.extra_inputs) {
    return InvalidArgumentError(
        "the success network takes " + std::to_string(net->input_size()) +
        " inputs and " + std::to_string(net->config().extra_inputs) +
        " side values; the examples have " + std::to_string(ex.state_size) +
        " and " + std::to_string(ex.extra_inputs));
  }
  for (int32_t a : ex.actions) {
    if (a < 0 || a >= net->num_actions()) {
      return InvalidArgumentError("an example's action is out of range");
    }
  }
  const auto start = std::chrono::steady_clock::now();
  // Whole episodes from the cut on are held out: floor(E h) of the E
  // episodes (the epsilon absorbs E h landing a rounding error below a whole
  // number), at least one when h > 0, so that an epoch is always chosen on
  // held-out data.
  const int episodes =
      ex.episodes.empty()
          ? 0
          : *std::max_element(ex.episodes.begin(), ex.episodes.end()) + 1;
  int held =
      static_cast<int>(std::floor(episodes * options.holdout_fraction + 1e-9));
  if (options.holdout_fraction > 0) held = std::max(held, 1);
  if (held >= episodes) {
    return InvalidArgumentError(
        "--holdout-fraction leaves no training episode of " +
        std::to_string(episodes));
  }
  const int cut = episodes - held;
  std::vector<int> train, holdout;
  for (size_t i = 0; i < n; ++i) {
    (ex.episodes[i] < cut ? train : holdout).push_back(static_cast<int>(i));
  }
  if (train.empty()) return InvalidArgumentError("no training examples");
  auto mean_label = [&](const std::vector<int>& rows) {
    double m = 0;
    for (int r : rows) m += ex.labels[r];
    return rows.empty() ? 0.0 : m / rows.size();
  };
  report->train_examples = static_cast<int>(train.size());
  report->holdout_examples = static_cast<int>(holdout.size());
  report->train_label_mean = mean_label(train);
  report->holdout_label_mean = mean_label(holdout);
  report->epochs.clear();

  nn::TrainerConfig tc;
  tc.loss.kind = nn::LossKind::kBinaryCrossEntropy;
  tc.adam.learning_rate = options.learning_rate;
  nn::Trainer trainer(net, tc);
  const nn::VectorT<float> initial = net->flat_params();
  nn::VectorT<float> best = initial;
  report->epochs.push_back(ScoreRows(ex, holdout, net));
  report->epoch_kept = 0;
  double best_bce = report->epochs[0].holdout_bce;

  std::vector<float> states, extras, labels;
  std::vector<int32_t> actions;
  std::vector<int> order = train;
  for (int epoch = 1; epoch <= options.epochs; ++epoch) {
    std::mt19937_64 rng(DeriveSeed(
        options.seed, {kShuffleStream, static_cast<uint64_t>(epoch)}));
    std::shuffle(order.begin(), order.end(), rng);
    double loss_sum = 0;
    int batches = 0;
    for (size_t begin = 0; begin < order.size(); begin += options.minibatch) {
      const std::vector<int> rows(
          order.begin() + begin,
          order.begin() + std::min(order.size(), begin + options.minibatch));
      FillBatch(ex, rows, &states, &extras, &actions, &labels);
      nn::TrainBatch batch;
      batch.states = states.data();
      batch.actions = actions.data();
      batch.targets = labels.data();
      batch.n = static_cast<int>(rows.size());
      batch.extras = ex.extra_inputs > 0 ? extras.data() : nullptr;
      StatusOr<float> loss = trainer.Step(batch, nullptr);
      if (!loss.ok()) {
        return loss.status().WithContext("epoch " + std::to_string(epoch));
      }
      loss_sum += *loss;
      ++batches;
    }
    EpochScore s = ScoreRows(ex, holdout, net);
    s.epoch = epoch;
    s.train_loss = batches > 0 ? loss_sum / batches : 0;
    report->epochs.push_back(s);
    // Without a holdout the last epoch is kept.
    if (holdout.empty() || s.holdout_bce < best_bce) {
      best_bce = s.holdout_bce;
      best = net->flat_params();
      report->epoch_kept = epoch;
    }
  }
  net->flat_params() = best;
  report->train_wall_s = Seconds(start);
  return Status::Ok();
}

StatusOr<SuccessFitReport> RefitSuccessCheckpoint(
    const proto::RunConfig& config, const std::string& in,
    const std::string& out, const SuccessFitOptions& options) {
  XG_RETURN_IF_ERROR(ValidateOptions(options));
  StatusOr<nn::LearnerCheckpointFile> file = nn::ReadLearnerCheckpointFile(in);
  if (!file.ok()) return file.status().WithContext("checkpoint " + in);
  if (!file->success.has_value()) {
    return FailedPreconditionError(
        "checkpoint " + in +
        " has no success network (learner.success_p.train was off)");
  }
  XG_ASSIGN_OR_RETURN(std::unique_ptr<nn::Network> net,
                      nn::NetworkFromProto(file->success->online.weights()));
  XG_ASSIGN_OR_RETURN(const CheckpointWeights weights,
                      LoadCheckpointWeights(config, in));
  SuccessFitReport report;
  const auto start = std::chrono::steady_clock::now();
  XG_ASSIGN_OR_RETURN(
      const SuccessExamples examples,
      CollectSuccessExamples(config, weights.weights,
                             net->config().extra_inputs, options));
  report.collect_wall_s = Seconds(start);
  report.episodes = options.episodes;
  report.laps = examples.laps;
  XG_RETURN_IF_ERROR(
      TrainSuccessNetwork(examples, options, net.get(), &report));

  // The learner's Adam state stays: a learner resuming from `out` goes on
  // from it (the refit's own moments describe another objective).
  *file->success->online.mutable_weights() =
      nn::WeightsToProto(*net, nn::TensorEncoding::kRawBytes);
  file->success->target =
      nn::WeightsToProto(*net, nn::TensorEncoding::kRawBytes);
  proto::SuccessFitRecord* r = file->header.mutable_success_fit();
  r->set_seed_base(options.seed_base);
  r->set_episodes(static_cast<uint32_t>(options.episodes));
  r->set_policy_epsilon(options.policy_epsilon);
  r->set_stride(static_cast<uint32_t>(options.stride));
  r->set_train_examples(static_cast<uint32_t>(report.train_examples));
  r->set_holdout_examples(static_cast<uint32_t>(report.holdout_examples));
  r->set_epoch_kept(static_cast<uint32_t>(report.epoch_kept));
  r->set_holdout_bce(report.epochs[report.epoch_kept].holdout_bce);
  r->set_holdout_bce_before(report.epochs[0].holdout_bce);
  XG_RETURN_IF_ERROR(nn::WriteLearnerCheckpointFile(out, std::move(*file)));
  return report;
}

}  // namespace xgdrl::eval
