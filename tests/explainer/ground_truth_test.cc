// Monte-Carlo ground truth through the service equals a direct rollout
// count written here from the documented contract (explainer/ground_truth.h)
// on an independently rebuilt env (full reset + replay per rollout).
#include "explainer/ground_truth.h"

#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <atomic>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <memory>
#include <random>
#include <sstream>
#include <thread>
#include <vector>

#include "agent/agent_env.h"
#include "agent/policy.h"
#include "common/seed.h"
#include "env/action.h"
#include "env/car_racing_env.h"
#include "env/track.h"
#include "env/track_io.h"
#include "explainer/calibration.h"
#include "explainer/client.h"
#include "explainer/episode_restore.h"
#include "explainer/episode_worker.h"
#include "explainer/explainer_core.h"
#include "explainer/explanation.h"
#include "explainer/state_input.h"
#include "nn/io/proto_convert.h"
#include "nn/net_config.h"
#include "proto/nn.pb.h"
#include "tests/explainer/test_util.h"
#include "transport/config_loader.h"
#include "transport/envelope.h"

namespace xgdrl::explainer {
namespace {

using std::chrono::milliseconds;

proto::EpisodeSnapshot FixedSnapshot() {
  proto::EpisodeSnapshot s;
  s.set_track_seed(3);
  // 40 agent steps: gas, then a little steering.
  for (int i = 0; i < 40; ++i) s.add_actions(i < 30 ? 4 : (i % 2 ? 3 : 5));
  *s.mutable_env() = testing::TestConfig().env();
  s.mutable_env()->set_max_frames(1000);
  return s;
}

struct Direct {
  int finished = 0;
  int64_t steps = 0;
  double ret = 0;
};

// The contract, step by step, from a fresh reset for every rollout.
Direct DirectCount(const proto::EpisodeSnapshot& snapshot,
                   agent::LocalPolicy* policy, int action, int k_rollouts,
                   uint64_t seed, double epsilon, int horizon) {
  auto env = agent::CreateEnv(StateSpec{});
  XG_CHECK(env.ok());
  Direct d;
  std::vector<float> state(3 * 96 * 96);
  for (int k = 0; k < k_rollouts; ++k) {
    agent::AgentEnv agent(env->get(), snapshot.env());
    XG_CHECK(agent.Reset(snapshot.track_seed()).ok());
    for (uint32_t a : snapshot.actions()) {
      XG_CHECK(agent.Step(*env::DiscreteAction(a)).ok());
    }
    std::mt19937_64 rng(DeriveSeed(seed, {uint64_t(action), uint64_t(k)}));
    int a = action;
    for (int step = 0;; ++step) {
      if (step > 0) {
        const double u = static_cast<double>(rng() >> 11) * 0x1.0p-53;
        if (u < epsilon) {
          a = static_cast<int>(rng() % 12);
        } else {
          (*env)->frames().WriteFloat(state.data());
          a = agent::ArgMax(policy->Q(state.data()));
        }
      }
      auto r = agent.Step(*env::DiscreteAction(a));
      XG_CHECK(r.ok());
      d.ret += r->reward;
      ++d.steps;
      if (r->done()) {
        d.finished += r->lap_finished;
        break;
      }
      if (step + 1 >= horizon) break;
    }
  }
  return d;
}

// A member whose Q is -2 x that of `network` (the head's parameters
// scaled): with two of them the ensemble's mean is -Q, so it takes the first
// network's worst action.
std::string FlippedQ(const std::string& network) {
  proto::NnWeights first;
  XG_CHECK(first.ParseFromString(network));
  auto flipped = nn::NetworkFromProto(first);
  XG_CHECK(flipped.ok());
  int64_t head = 0;
  for (const nn::ParamSpec& spec : (*flipped)->layers().back()->param_specs()) {
    head += spec.size();
  }
  XG_CHECK(head > 0);
  (*flipped)->flat_params().tail(head) *= -2.0f;
  return nn::WeightsToProto(**flipped).SerializeAsString();
}

// The service's threaded ground truth of a Q ensemble (its batch networks
// rebuilt per thread, members included) counts what the ensemble policy
// does, step by step.
TEST(GroundTruthTest, ServiceCountsTheQEnsemblesRollouts) {
  proto::WeightsUpdate weights = testing::MakeWeights(1, 11);
  const proto::WeightsUpdate alone = weights;
  for (int m = 0; m < 2; ++m) {
    weights.add_q_ensemble(FlippedQ(weights.network()));
  }
  proto::RunConfig config = testing::TestConfig();
  config.mutable_explainer()->set_ground_truth_threads(3);
  transport::Context context;
  auto pub = transport::Socket::Create(&context, transport::SocketKind::kPub);
  ASSERT_TRUE(pub.ok());
  ASSERT_TRUE(pub->Bind("tcp://127.0.0.1:*").ok());
  testing::RunningService service(config, *pub->LastEndpoint());
  auto client = ExplainClient::Connect(&context, service.endpoint());
  ASSERT_TRUE(client.ok());
  proto::Envelope envelope;
  *envelope.mutable_weights() = weights;
  for (int i = 0; i < 500; ++i) {
    ASSERT_TRUE(pub->Send(transport::EncodeEnvelope(envelope)).ok());
    if ((*client)->GetStatus(milliseconds(5000))->weights_version() == 1) break;
  }
  constexpr int kK = 2, kHorizon = 30;
  constexpr double kEpsilon = 0;
  proto::GroundTruthRequest request;
  *request.mutable_state()->mutable_snapshot() = FixedSnapshot();
  request.set_rollouts_per_action(kK);
  request.set_seed(77);
  request.set_epsilon(kEpsilon);
  request.set_horizon_steps(kHorizon);
  auto gt = (*client)->GroundTruth(request, milliseconds(120000));
  ASSERT_TRUE(gt.ok()) << gt.status() << service.log();
  ASSERT_EQ(gt->actions_size(), 12);
  agent::LocalPolicy policy(StateSpec{});
  ASSERT_TRUE(policy.Install(weights).ok());
  ASSERT_EQ(policy.q_networks(), 3);
  agent::LocalPolicy first(StateSpec{});
  ASSERT_TRUE(first.Install(alone).ok());
  bool differs_from_first = false;
  for (int a : {0, 5, 11}) {
    const Direct d =
        DirectCount(FixedSnapshot(), &policy, a, kK, 77, kEpsilon, kHorizon);
    EXPECT_DOUBLE_EQ(gt->actions(a).mean_steps(), double(d.steps) / kK) << a;
    EXPECT_NEAR(gt->actions(a).mean_return(), d.ret / kK, 1e-9) << a;
    const Direct f =
        DirectCount(FixedSnapshot(), &first, a, kK, 77, kEpsilon, kHorizon);
    differs_from_first |= std::abs(f.ret - d.ret) > 1e-6;
  }
  EXPECT_TRUE(differs_from_first);  // else the members would go unseen
}

TEST(GroundTruthTest, ServiceMatchesADirectRolloutCount) {
  const proto::WeightsUpdate weights = testing::MakeWeights(1, 99);
  transport::Context context;
  auto pub = transport::Socket::Create(&context, transport::SocketKind::kPub);
  ASSERT_TRUE(pub.ok());
  ASSERT_TRUE(pub->Bind("tcp://127.0.0.1:*").ok());
  testing::RunningService service(testing::TestConfig(), *pub->LastEndpoint());
  auto client = ExplainClient::Connect(&context, service.endpoint());
  ASSERT_TRUE(client.ok());
  proto::Envelope envelope;
  *envelope.mutable_weights() = weights;
  for (int i = 0; i < 500; ++i) {
    ASSERT_TRUE(pub->Send(transport::EncodeEnvelope(envelope)).ok());
    if ((*client)->GetStatus(milliseconds(5000))->weights_version() == 1) break;
  }

  constexpr int kK = 2, kHorizon = 12;
  constexpr double kEpsilon = 0.3;
  proto::GroundTruthRequest request;
  *request.mutable_state()->mutable_snapshot() = FixedSnapshot();
  request.set_rollouts_per_action(kK);
  request.set_seed(1234);
  request.set_epsilon(kEpsilon);
  request.set_horizon_steps(kHorizon);
  auto gt = (*client)->GroundTruth(request, milliseconds(120000));
  ASSERT_TRUE(gt.ok()) << gt.status() << service.log();
  ASSERT_EQ(gt->actions_size(), 12);
  EXPECT_EQ(gt->start_step(), 40u);
  EXPECT_EQ(gt->weights_version(), 1u);

  agent::LocalPolicy policy(StateSpec{});
  ASSERT_TRUE(policy.Install(weights).ok());
  for (int a : {0, 4, 7, 11}) {
    const proto::ActionGroundTruth& got = gt->actions(a);
    const Direct d =
        DirectCount(FixedSnapshot(), &policy, a, kK, 1234, kEpsilon, kHorizon);
    EXPECT_EQ(got.rollouts(), static_cast<uint32_t>(kK));
    EXPECT_EQ(got.lap_finished(), static_cast<uint32_t>(d.finished)) << a;
    EXPECT_DOUBLE_EQ(got.mean_steps(), double(d.steps) / kK) << a;
    EXPECT_NEAR(got.mean_return(), d.ret / kK, 1e-9) << a;
    EXPECT_DOUBLE_EQ(got.p_monte_carlo(), double(d.finished) / kK);
    EXPECT_LE(got.wilson_low(), got.p_monte_carlo());
    EXPECT_GE(got.wilson_high(), got.p_monte_carlo());
  }
  // Both estimates sit next to the count.
  EXPECT_EQ(gt->explanation().actions_size(), 12);
  EXPECT_NE(gt->text().find("Wilson"), std::string::npos);
  // The same seed gives the same answer.
  auto again = (*client)->GroundTruth(request, milliseconds(120000));
  ASSERT_TRUE(again.ok());
  for (int a = 0; a < 12; ++a) {
    EXPECT_EQ(again->actions(a).mean_return(), gt->actions(a).mean_return());
  }
}

// Frame stack 4 end to end in the service (the worker's env used to be the
// default stack 3, so snapshots of any other depth were refused), with the
// time-aware success network and calibrated values served beside the raw.
TEST(GroundTruthTest, StackFourSnapshotsWithSuccessNetworkAndCalibration) {
  proto::RunConfig config = testing::TestConfig();
  config.mutable_env()->set_frame_stack(4);
  proto::WeightsUpdate weights;
  weights.set_version(1);
  nn::NetConfig qc = nn::PaperQConfig();
  qc.in_channels = 4;
  nn::NetConfig sc = nn::PaperPConfig();
  sc.in_channels = 4;
  sc.extra_inputs = 1;
  auto q = nn::Network::Create(qc, 3);
  auto sn = nn::Network::Create(sc, 4);
  ASSERT_TRUE(q.ok() && sn.ok());
  weights.set_network(nn::WeightsToProto(**q).SerializeAsString());
  weights.set_p_success_network(nn::WeightsToProto(**sn).SerializeAsString());

  proto::CalibrationFile file;
  file.set_format_version(kCalibrationFormatVersion);
  *file.add_methods() = *FitIsotonic(kMethodSuccess, {0.0, 1.0}, {0.25, 0.75});
  const std::string cal_path = ::testing::TempDir() + "/xgdrl_gt_cal_" +
                               std::to_string(::getpid()) + ".json";
  ASSERT_TRUE(SaveCalibrationFile(cal_path, file).ok());

  transport::Context context;
  ExplainerOptions options;
  options.config = config;
  options.endpoint = "tcp://127.0.0.1:*";
  options.calibration_path = cal_path;
  std::ostringstream log;
  options.log = &log;
  auto service = ExplainerService::Create(options, &context);
  ASSERT_TRUE(service.ok()) << service.status();
  ASSERT_TRUE((*service)->InstallWeights(weights).ok());
  std::atomic<bool> stop{false};
  std::thread serving([&] {
    const Status s = (*service)->Run([&] { return stop.load(); });
    EXPECT_TRUE(s.ok()) << s;
  });
  auto client = ExplainClient::Connect(&context, (*service)->endpoint());
  ASSERT_TRUE(client.ok());

  proto::EpisodeSnapshot snapshot = FixedSnapshot();
  *snapshot.mutable_env() = config.env();
  snapshot.mutable_env()->set_max_frames(1000);
  proto::ExplainRequest why;
  why.set_question(proto::WHY);
  *why.mutable_state()->mutable_snapshot() = snapshot;
  auto e = (*client)->Explain(why, milliseconds(60000));
  ASSERT_TRUE(e.ok()) << e.status() << log.str();
  ASSERT_EQ(e->actions_size(), 12);
  for (const proto::ActionExplanation& a : e->actions()) {
    ASSERT_TRUE(a.has_p_success());
    ASSERT_EQ(a.calibrated_size(), 1);
    EXPECT_EQ(a.calibrated(0).method(), kMethodSuccess);
    EXPECT_DOUBLE_EQ(a.calibrated(0).raw(), a.p_success());
    EXPECT_DOUBLE_EQ(a.calibrated(0).value(),
                     a.p_success() >= 1.0 ? 0.75 : 0.25);
  }
  EXPECT_NE(e->text().find("calibrated"), std::string::npos) << e->text();
  // The success network saw 40 agent steps x 3 frames of 1000 gone.
  std::vector<float> input(4 * 96 * 96);
  {
    SnapshotLimits limits;
    limits.state = transport::StateSpecOf(config);
    ASSERT_EQ(limits.state.frame_stack, 4);
    auto env = agent::CreateEnv(limits.state);
    ASSERT_TRUE(env.ok());
    auto restored = RestoredEpisode::Restore(snapshot, limits, env->get());
    ASSERT_TRUE(restored.ok()) << restored.status();
    const std::vector<float> in = ToNetworkInput(restored->pixels());
    const float time_left = 1.0f - 40 * 3 / 1000.0f;
    auto out = (*sn)->Forward(in.data(), 1, &time_left);
    EXPECT_FLOAT_EQ(e->actions(5).p_success(), out(5, 0));
  }

  proto::GroundTruthRequest gt;
  *gt.mutable_state()->mutable_snapshot() = snapshot;
  gt.set_rollouts_per_action(2);
  gt.set_epsilon(0.2);
  gt.set_horizon_steps(5);
  auto truth = (*client)->GroundTruth(gt, milliseconds(120000));
  ASSERT_TRUE(truth.ok()) << truth.status() << log.str();
  EXPECT_EQ(truth->actions_size(), 12);
  EXPECT_EQ(truth->start_step(), 40u);
  stop = true;
  serving.join();
  ::unlink(cal_path.c_str());
}

TEST(GroundTruthTest, RestoredEpisodeMatchesTheReplayedState) {
  auto env = agent::CreateEnv(StateSpec{});
  ASSERT_TRUE(env.ok());
  const proto::EpisodeSnapshot snapshot = FixedSnapshot();
  auto restored = RestoredEpisode::Restore(snapshot, {}, env->get());
  ASSERT_TRUE(restored.ok()) << restored.status();
  EXPECT_EQ(restored->agent_steps(), 40);
  EXPECT_EQ(restored->remaining_agent_steps(), (1000 - 120) / 3 + 1);
  // A second env, stepped by hand, sees the same frames and return.
  auto other = agent::CreateEnv(StateSpec{});
  ASSERT_TRUE(other.ok());
  agent::AgentEnv agent(other->get(), snapshot.env());
  ASSERT_TRUE(agent.Reset(3).ok());
  for (uint32_t a : snapshot.actions()) {
    ASSERT_TRUE(agent.Step(*env::DiscreteAction(a)).ok());
  }
  std::vector<uint8_t> pixels((*other)->frames().size());
  (*other)->frames().WriteUint8(pixels.data());
  EXPECT_EQ(pixels, restored->pixels());
  EXPECT_DOUBLE_EQ(agent.episode_return(), restored->running_return());

  // Bad snapshots are refused.
  proto::EpisodeSnapshot bad = snapshot;
  bad.add_actions(12);
  EXPECT_EQ(RestoredEpisode::Restore(bad, {}, env->get()).status().code(),
            StatusCode::kInvalidArgument);
  bad = snapshot;
  bad.clear_track_seed();
  EXPECT_EQ(RestoredEpisode::Restore(bad, {}, env->get()).status().code(),
            StatusCode::kInvalidArgument);
  bad = snapshot;
  bad.set_track_file("/nonexistent/track.json");
  EXPECT_FALSE(RestoredEpisode::Restore(bad, {}, env->get()).ok());
}

// A peer names track files only inside explainer.track_dir, by plain name,
// and never blocks the worker; or it sends the file's bytes.
TEST(GroundTruthTest, SnapshotTrackFilesComeFromTheTrackDirOrInline) {
  auto env = agent::CreateEnv(StateSpec{});
  ASSERT_TRUE(env.ok());
  const std::string dir =
      ::testing::TempDir() + "/gt_track_dir_" + std::to_string(::getpid());
  std::filesystem::remove_all(dir);
  ASSERT_TRUE(std::filesystem::create_directories(dir));
  StatusOr<env::Track> track = env::GenerateTrack(3);
  ASSERT_TRUE(track.ok());
  ASSERT_TRUE(env::WriteTrackJson(*track, dir + "/t3.json").ok());
  ASSERT_EQ(mkfifo((dir + "/pipe.json").c_str(), 0600), 0);
  SnapshotLimits limits;
  limits.track_dir = dir;

  proto::EpisodeSnapshot by_name = FixedSnapshot();
  by_name.set_track_file("t3.json");
  // No track_dir configured: refused whatever the name.
  EXPECT_EQ(RestoredEpisode::Restore(by_name, {}, env->get()).status().code(),
            StatusCode::kPermissionDenied);
  auto from_file = RestoredEpisode::Restore(by_name, limits, env->get());
  ASSERT_TRUE(from_file.ok()) << from_file.status();
  const std::vector<uint8_t> file_pixels = from_file->pixels();

  for (const char* name : {"../t3.json", "/etc/passwd", "sub/t3.json", ".."}) {
    proto::EpisodeSnapshot bad = by_name;
    bad.set_track_file(name);
    EXPECT_EQ(RestoredEpisode::Restore(bad, limits, env->get()).status().code(),
              StatusCode::kInvalidArgument)
        << name;
  }
  proto::EpisodeSnapshot pipe = by_name;
  pipe.set_track_file("pipe.json");  // no writer: a blocking open would hang
  EXPECT_EQ(RestoredEpisode::Restore(pipe, limits, env->get()).status().code(),
            StatusCode::kInvalidArgument);

  std::ifstream in(dir + "/t3.json");
  proto::EpisodeSnapshot inline_json = FixedSnapshot();
  inline_json.set_track_json(std::string(std::istreambuf_iterator<char>(in),
                                         std::istreambuf_iterator<char>()));
  auto from_bytes = RestoredEpisode::Restore(inline_json, {}, env->get());
  ASSERT_TRUE(from_bytes.ok()) << from_bytes.status();
  EXPECT_EQ(from_bytes->pixels(), file_pixels);
  inline_json.set_track_json("{\"tiles\": 3}");
  EXPECT_FALSE(RestoredEpisode::Restore(inline_json, {}, env->get()).ok());
  std::filesystem::remove_all(dir);
}

// n envs, each with FixedSnapshot() restored on it (the paper's state).
struct RestoredEnvs {
  std::vector<std::unique_ptr<env::CarRacingEnv>> envs;
  std::vector<RestoredEpisode> restored;
};
RestoredEnvs RestoreFixedSnapshot(int n) {
  RestoredEnvs r;
  r.restored.reserve(n);
  for (int i = 0; i < n; ++i) {
    auto env = agent::CreateEnv(StateSpec{});
    XG_CHECK(env.ok()) << env.status();
    r.envs.push_back(std::move(env).value());
    auto episode =
        RestoredEpisode::Restore(FixedSnapshot(), {}, r.envs.back().get());
    XG_CHECK(episode.ok()) << episode.status();
    r.restored.push_back(std::move(episode).value());
  }
  return r;
}

// Lockstep rollouts on any number of envs give bitwise the sequential
// (batch-1) result: each rollout depends on (seed, action, index) only, and
// the envs end at the start state.
// A snapshot replays its action indices through its own env.steer and
// env.brake: a set the env refuses, or one of another size than the
// explainer's networks, is refused; a valid finer set replays its own
// actions.
TEST(GroundTruthTest, SnapshotActionSetMustBeValidAndTheExplainersSize) {
  auto env = agent::CreateEnv(StateSpec{});
  ASSERT_TRUE(env.ok());
  const SnapshotLimits paper_limits;  // 12 actions
  auto paper =
      RestoredEpisode::Restore(FixedSnapshot(), paper_limits, env->get());
  ASSERT_TRUE(paper.ok()) << paper.status();
  const std::vector<uint8_t> paper_pixels = paper->pixels();

  proto::EpisodeSnapshot fine = FixedSnapshot();
  for (float v : {-1.0f, -0.2f, 0.0f, 0.2f, 1.0f})
    fine.mutable_env()->add_steer(v);
  fine.mutable_env()->set_num_actions(20);
  const Status wrong_size =
      RestoredEpisode::Restore(fine, paper_limits, env->get()).status();
  EXPECT_EQ(wrong_size.code(), StatusCode::kInvalidArgument);
  EXPECT_NE(wrong_size.message().find("20 actions"), std::string::npos)
      << wrong_size;

  SnapshotLimits fine_limits;
  fine_limits.state.num_actions = 20;
  auto restored = RestoredEpisode::Restore(fine, fine_limits, env->get());
  ASSERT_TRUE(restored.ok()) << restored.status();
  EXPECT_NE(restored->pixels(), paper_pixels);  // 3, 4, 5 steer otherwise

  proto::EpisodeSnapshot bad = fine;
  bad.mutable_env()->set_steer(1, -2);
  EXPECT_EQ(
      RestoredEpisode::Restore(bad, fine_limits, env->get()).status().code(),
      StatusCode::kInvalidArgument);
  bad = FixedSnapshot();
  bad.mutable_env()->set_brake(2);
  EXPECT_EQ(
      RestoredEpisode::Restore(bad, paper_limits, env->get()).status().code(),
      StatusCode::kInvalidArgument);
}

TEST(GroundTruthTest, LockstepEqualsSequentialWhateverTheWidth) {
  constexpr int kEnvs = 5;
  auto [envs, restored] = RestoreFixedSnapshot(kEnvs);
  const proto::WeightsUpdate weights = testing::MakeWeights(1, 7);
  agent::LocalPolicy policy(StateSpec{});
  ASSERT_TRUE(policy.Install(weights).ok());
  proto::NnWeights net_proto;
  ASSERT_TRUE(net_proto.ParseFromString(weights.network()));
  auto q = nn::NetworkFromProto(net_proto);
  ASSERT_TRUE(q.ok());

  GroundTruthOptions o;
  o.rollouts_per_action = 3;
  o.seed = 77;
  o.epsilon = 0.3;
  o.horizon_steps = 15;
  auto sequential = RunGroundTruth(&restored[0], &policy, o);
  ASSERT_TRUE(sequential.ok()) << sequential.status();
  int64_t steps = 0;
  for (const ActionOutcome& a : sequential->actions) steps += a.sum_steps;
  EXPECT_EQ(sequential->agent_steps, static_cast<uint64_t>(steps));

  for (int width : {1, 2, kEnvs}) {
    std::vector<RestoredEpisode*> starts;
    for (int i = 0; i < width; ++i) starts.push_back(&restored[i]);
    auto lockstep = RunGroundTruthLockstep(starts, q->get(), o);
    ASSERT_TRUE(lockstep.ok()) << lockstep.status();
    EXPECT_EQ(lockstep->agent_steps, sequential->agent_steps) << width;
    ASSERT_EQ(lockstep->actions.size(), 12u);
    for (int a = 0; a < 12; ++a) {
      const ActionOutcome& x = lockstep->actions[a];
      const ActionOutcome& y = sequential->actions[a];
      EXPECT_EQ(x.rollouts, 3);
      EXPECT_EQ(x.lap_finished, y.lap_finished) << width << " " << a;
      EXPECT_EQ(x.cut_by_horizon, y.cut_by_horizon) << width << " " << a;
      EXPECT_EQ(x.sum_steps, y.sum_steps) << width << " " << a;
      EXPECT_EQ(x.sum_return, y.sum_return) << width << " " << a;
    }
  }
  for (int i = 0; i < kEnvs; ++i) {
    std::vector<uint8_t> pixels(envs[i]->frames().size());
    envs[i]->frames().WriteUint8(pixels.data());
    EXPECT_EQ(pixels, restored[i].pixels()) << i;
  }

  // A network that does not fit the state is refused.
  auto q12 = nn::Network::Create(nn::PaperQConfig(), 1);
  ASSERT_TRUE(q12.ok());
  o.state.num_actions = 5;
  EXPECT_EQ(
      RunGroundTruthLockstep({&restored[0]}, q12->get(), o).status().code(),
      StatusCode::kInvalidArgument);
}

// Threads: each worker with its own envs and network copy, sharing the
// rollouts of one request, give bitwise the one-thread result, and a
// network shared between workers is refused.
TEST(GroundTruthTest, ThreadsGiveBitwiseTheOneThreadResult) {
  constexpr int kWorkers = 3, kEnvsPerWorker = 2;
  auto [envs, restored] = RestoreFixedSnapshot(kWorkers * kEnvsPerWorker);
  const proto::WeightsUpdate weights = testing::MakeWeights(1, 11);
  agent::LocalPolicy policy(StateSpec{});
  ASSERT_TRUE(policy.Install(weights).ok());
  proto::NnWeights net_proto;
  ASSERT_TRUE(net_proto.ParseFromString(weights.network()));
  std::vector<std::unique_ptr<nn::Network>> nets;
  for (int t = 0; t < kWorkers; ++t) {
    auto q = nn::NetworkFromProto(net_proto);
    ASSERT_TRUE(q.ok());
    nets.push_back(std::move(q).value());
  }

  GroundTruthOptions o;
  o.rollouts_per_action = 4;
  o.seed = 5;
  o.epsilon = 0.25;
  o.horizon_steps = 12;
  auto one = RunGroundTruth(&restored[0], &policy, o);
  ASSERT_TRUE(one.ok()) << one.status();

  for (int count : {1, 2, kWorkers}) {
    for (int width : {1, kEnvsPerWorker}) {
      std::vector<RolloutWorker> workers(count);
      for (int t = 0; t < count; ++t) {
        for (int e = 0; e < width; ++e) {
          workers[t].starts.push_back(&restored[t * kEnvsPerWorker + e]);
        }
        workers[t].q = nets[t].get();
      }
      auto many = RunGroundTruthParallel(workers, o);
      ASSERT_TRUE(many.ok()) << many.status();
      EXPECT_EQ(many->agent_steps, one->agent_steps) << count << "x" << width;
      ASSERT_EQ(many->actions.size(), one->actions.size());
      for (size_t a = 0; a < one->actions.size(); ++a) {
        const ActionOutcome& x = many->actions[a];
        const ActionOutcome& y = one->actions[a];
        EXPECT_EQ(x.rollouts, y.rollouts);
        EXPECT_EQ(x.lap_finished, y.lap_finished);
        EXPECT_EQ(x.cut_by_horizon, y.cut_by_horizon);
        EXPECT_EQ(x.sum_steps, y.sum_steps)
            << count << "x" << width << " " << a;
        // Bitwise: the same doubles summed in the same order.
        EXPECT_EQ(std::memcmp(&x.sum_return, &y.sum_return, sizeof(double)), 0)
            << count << "x" << width << " " << a;
      }
    }
  }
  // Every env is back at the start state.
  for (size_t i = 0; i < envs.size(); ++i) {
    std::vector<uint8_t> pixels(envs[i]->frames().size());
    envs[i]->frames().WriteUint8(pixels.data());
    EXPECT_EQ(pixels, restored[i].pixels()) << i;
  }
  std::vector<RolloutWorker> sharing = {{{&restored[0]}, nets[0].get(), {}},
                                        {{&restored[2]}, nets[0].get(), {}}};
  EXPECT_EQ(RunGroundTruthParallel(sharing, o).status().code(),
            StatusCode::kInvalidArgument);
  // Nor may one worker's ensemble member be another's Q-network.
  std::vector<RolloutWorker> sharing_member = {
      {{&restored[0]}, nets[0].get(), {}},
      {{&restored[2]}, nets[1].get(), {nets[0].get()}}};
  EXPECT_EQ(RunGroundTruthParallel(sharing_member, o).status().code(),
            StatusCode::kInvalidArgument);
  EXPECT_EQ(RunGroundTruthParallel({}, o).status().code(),
            StatusCode::kInvalidArgument);
}

// With a Q ensemble the threaded rollouts act on the mean of the members'
// Q-values bitwise as LocalPolicy (the sequential path) does, and that is
// another policy than the first network's alone.
TEST(GroundTruthTest, AQEnsembleActsOnTheMeanInEveryPath) {
  constexpr int kWorkers = 2, kMembers = 2;
  auto [envs, restored] = RestoreFixedSnapshot(kWorkers);
  proto::WeightsUpdate weights = testing::MakeWeights(1, 11);
  const proto::WeightsUpdate alone = weights;
  for (int m = 0; m < kMembers; ++m) {
    weights.add_q_ensemble(FlippedQ(weights.network()));
  }
  agent::LocalPolicy policy(StateSpec{}), first(StateSpec{});
  ASSERT_TRUE(policy.Install(weights).ok());
  ASSERT_EQ(policy.q_networks(), 1 + kMembers);
  ASSERT_TRUE(first.Install(alone).ok());
  std::vector<std::unique_ptr<nn::Network>> nets;
  std::vector<RolloutWorker> workers(kWorkers);
  for (int t = 0; t < kWorkers; ++t) {
    workers[t].starts = {&restored[t]};
    for (int k = 0; k <= kMembers; ++k) {
      proto::NnWeights net_proto;
      ASSERT_TRUE(net_proto.ParseFromString(
          k == 0 ? weights.network() : weights.q_ensemble(k - 1)));
      auto q = nn::NetworkFromProto(net_proto);
      ASSERT_TRUE(q.ok());
      nets.push_back(std::move(q).value());
      if (k == 0) {
        workers[t].q = nets.back().get();
      } else {
        workers[t].members.push_back(nets.back().get());
      }
    }
  }
  GroundTruthOptions o;
  o.rollouts_per_action = 2;
  o.seed = 5;
  o.epsilon = 0;
  o.horizon_steps = 30;
  auto sequential = RunGroundTruth(&restored[0], &policy, o);
  ASSERT_TRUE(sequential.ok()) << sequential.status();
  auto threaded = RunGroundTruthParallel(workers, o);
  ASSERT_TRUE(threaded.ok()) << threaded.status();
  auto of_first = RunGroundTruth(&restored[0], &first, o);
  ASSERT_TRUE(of_first.ok()) << of_first.status();
  ASSERT_EQ(threaded->actions.size(), sequential->actions.size());
  bool differs_from_first = false;
  for (size_t a = 0; a < sequential->actions.size(); ++a) {
    const ActionOutcome& x = threaded->actions[a];
    const ActionOutcome& y = sequential->actions[a];
    EXPECT_EQ(x.sum_steps, y.sum_steps) << a;
    EXPECT_EQ(std::memcmp(&x.sum_return, &y.sum_return, sizeof(double)), 0)
        << a;
    differs_from_first |= of_first->actions[a].sum_return != y.sum_return;
  }
  EXPECT_TRUE(differs_from_first);
}

// A subset of first actions gets exactly the full request's rollouts for
// those actions; with epsilon 0 the one simulated rollout per action
// counts K times and equals K independently simulated ones.
TEST(GroundTruthTest, SubsetsAndDeterministicRolloutsMatchTheFullRun) {
  auto env = agent::CreateEnv(StateSpec{});
  ASSERT_TRUE(env.ok());
  auto restored = RestoredEpisode::Restore(FixedSnapshot(), {}, env->get());
  ASSERT_TRUE(restored.ok());
  agent::LocalPolicy policy(StateSpec{});
  ASSERT_TRUE(policy.Install(testing::MakeWeights(1, 7)).ok());
  GroundTruthOptions o;
  o.rollouts_per_action = 3;
  o.seed = 5;
  o.epsilon = 0.3;
  o.horizon_steps = 12;
  auto full = RunGroundTruth(&*restored, &policy, o);
  ASSERT_TRUE(full.ok()) << full.status();
  o.first_actions = {7, 2};
  auto subset = RunGroundTruth(&*restored, &policy, o);
  ASSERT_TRUE(subset.ok()) << subset.status();
  ASSERT_EQ(subset->actions.size(), 2u);
  for (int i = 0; i < 2; ++i) {
    const ActionOutcome& x = subset->actions[i];
    const ActionOutcome& y = full->actions[o.first_actions[i]];
    EXPECT_EQ(x.action, o.first_actions[i]);
    EXPECT_EQ(x.sum_steps, y.sum_steps);
    EXPECT_EQ(x.sum_return, y.sum_return);
    EXPECT_EQ(x.lap_finished, y.lap_finished);
  }
  // Greedy rollouts: 4 simulated (epsilon tiny but positive: every draw is
  // above it, so they act greedily) versus 1 simulated and counted 4 times.
  o.first_actions = {4};
  o.rollouts_per_action = 4;
  o.epsilon = 1e-300;
  auto simulated = RunGroundTruth(&*restored, &policy, o);
  o.epsilon = 0;
  auto counted = RunGroundTruth(&*restored, &policy, o);
  ASSERT_TRUE(simulated.ok() && counted.ok());
  EXPECT_EQ(counted->actions[0].rollouts, 4);
  EXPECT_EQ(counted->actions[0].sum_steps, simulated->actions[0].sum_steps);
  EXPECT_EQ(counted->actions[0].sum_return, simulated->actions[0].sum_return);
  EXPECT_EQ(counted->actions[0].lap_finished,
            simulated->actions[0].lap_finished);
  EXPECT_EQ(counted->agent_steps * 4, simulated->agent_steps);
  o.first_actions = {12};
  EXPECT_EQ(RunGroundTruth(&*restored, &policy, o).status().code(),
            StatusCode::kInvalidArgument);
}

TEST(GroundTruthTest, OverBudgetIsRefusedUpFront) {
  auto env = agent::CreateEnv(StateSpec{});
  ASSERT_TRUE(env.ok());
  auto restored = RestoredEpisode::Restore(FixedSnapshot(), {}, env->get());
  ASSERT_TRUE(restored.ok());
  agent::LocalPolicy policy(StateSpec{});
  ASSERT_TRUE(policy.Install(testing::MakeWeights(1, 1)).ok());
  GroundTruthOptions o;
  o.rollouts_per_action = 64;
  o.max_agent_steps = 1000;
  auto r = RunGroundTruth(&*restored, &policy, o);
  EXPECT_EQ(r.status().code(), StatusCode::kOutOfRange);
  EXPECT_NE(r.status().message().find("budget"), std::string::npos);
}

}  // namespace
}  // namespace xgdrl::explainer

namespace xgdrl::explainer {
namespace {

// A cancelled worker answers CANCELLED before its first rollout step (the
// service cancels at shutdown, which so never waits for a ground truth to
// finish), and the same worker then answers the next job in full.
TEST(EpisodeWorkerTest, CancelStopsGroundTruthAndTheWorkerServesOn) {
  const proto::RunConfig config = testing::TestConfig();
  StatusOr<ExplainerSettings> settings = ResolveSettings(config);
  ASSERT_TRUE(settings.ok()) << settings.status();
  ExplainerCore core(*settings, CalibrationSet());
  EpisodeWorker worker(&core);

  EpisodeJob job;
  job.request_id = 7;
  proto::GroundTruthRequest* r = job.request.mutable_ground_truth_request();
  *r->mutable_state()->mutable_snapshot() = FixedSnapshot();
  r->set_rollouts_per_action(2);
  r->set_seed(99);
  r->set_epsilon(0.1);
  r->set_horizon_steps(5);
  job.weights =
      std::make_shared<const proto::WeightsUpdate>(testing::MakeWeights(1, 5));

  std::atomic<bool> cancel{true};
  const proto::ExplainEnvelope cancelled = worker.Answer(job, &cancel);
  EXPECT_EQ(cancelled.request_id(), 7u);
  ASSERT_EQ(cancelled.body_case(), proto::ExplainEnvelope::kError);
  EXPECT_EQ(cancelled.error().code(), "CANCELLED")
      << cancelled.error().message();

  cancel = false;
  const proto::ExplainEnvelope done = worker.Answer(job, &cancel);
  ASSERT_EQ(done.body_case(), proto::ExplainEnvelope::kGroundTruth)
      << done.error().message();
  const proto::GroundTruthReply& gt = done.ground_truth();
  ASSERT_EQ(gt.actions_size(), 12);
  for (const proto::ActionGroundTruth& a : gt.actions()) {
    EXPECT_EQ(a.rollouts(), 2);
    // Every rollout is cut by the 5-step horizon (the lap takes longer).
    EXPECT_EQ(a.cut_by_horizon(), 2) << a.action();
  }
  // 12 actions x 2 rollouts x 5 steps.
  EXPECT_EQ(gt.agent_steps(), 120u);
}

}  // namespace
}  // namespace xgdrl::explainer
