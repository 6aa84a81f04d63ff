// xgdrl-bench nn: latency of the Q/P networks on this machine.
//
// Prints medians over --runs repetitions of:
//   forward, batch 1 (an actor choosing an action)
//   forward, batch --batch (explainer / evaluation)
//   one learner step per network at batch --batch: target-network forward
//   on next states, targets r + gamma * max_a' (0 if done), online forward,
//   backward, Adam; then Q and P together
// for each thread count in --threads. Inputs are seeded random data.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <ctime>
#include <iostream>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "common/flags.h"
#include "common/seed.h"
#include "nn/network.h"
#include "nn/thread_pool.h"
#include "nn/trainer.h"

namespace xgdrl {
namespace {

using Clock = std::chrono::steady_clock;

double ThreadCpuMs() {
  timespec ts;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return ts.tv_sec * 1e3 + ts.tv_nsec * 1e-6;
}

double Median(std::vector<double> v) {
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  return v[v.size() / 2];
}

// Median wall time and median CPU time of the calling thread. On a loaded
// machine wall time includes preemption; with one thread the CPU time is
// the work itself.
struct Timing {
  double wall_ms;
  double cpu_ms;
};

template <typename F>
Timing Measure(int runs, F&& fn) {
  fn();  // warm-up: grows buffers and scratch
  std::vector<double> wall, cpu;
  wall.reserve(runs);
  cpu.reserve(runs);
  for (int r = 0; r < runs; ++r) {
    const auto t0 = Clock::now();
    const double c0 = ThreadCpuMs();
    fn();
    cpu.push_back(ThreadCpuMs() - c0);
    wall.push_back(
        std::chrono::duration<double, std::milli>(Clock::now() - t0).count());
  }
  return {Median(wall), Median(cpu)};
}

struct Learner {
  std::unique_ptr<nn::Network> online;
  std::unique_ptr<nn::Network> target;
  std::unique_ptr<nn::Trainer> trainer;
};

StatusOr<Learner> MakeLearner(const nn::NetConfig& config, uint64_t seed,
                              nn::ThreadPool* pool) {
  Learner l;
  XG_ASSIGN_OR_RETURN(l.online, nn::Network::Create(config, seed));
  XG_ASSIGN_OR_RETURN(l.target, nn::Network::Create(config, seed));
  l.online->set_thread_pool(pool);
  l.target->set_thread_pool(pool);
  nn::TrainerConfig tc;
  l.trainer = std::make_unique<nn::Trainer>(l.online.get(), tc);
  return l;
}

struct Batch {
  std::vector<float> states, next_states, rewards, targets, td;
  std::vector<int32_t> actions;
  std::vector<uint8_t> done;
};

void LearnerStep(Learner& l, Batch& b, int n) {
  auto q_next = l.target->Forward(b.next_states.data(), n);
  for (int i = 0; i < n; ++i) {
    b.targets[i] =
        b.rewards[i] + (b.done[i] ? 0.0f : 0.95f * q_next.col(i).maxCoeff());
  }
  nn::TrainBatch tb{b.states.data(), b.actions.data(), b.targets.data(),
                    nullptr, n};
  XG_CHECK(l.trainer->Step(tb, b.td.data()).ok());
}

int RunNn(const std::vector<std::string>& args) {
  FlagSet flags("xgdrl-bench nn",
                "Median latency of forward and learner steps of the Q/P "
                "networks (--net: the paper's, or the solve preset's larger "
                "bodies).");
  int64_t runs = 60;
  std::string net = "paper";
  int64_t channels = 3;
  int64_t batch = 64;
  int64_t seed = 1;
  std::vector<std::string> threads = {"1", "2"};
  flags.AddInt("runs", &runs, "repetitions per figure (batch-1: x20)");
  flags.AddInt("batch", &batch, "batch size for the batched figures");
  flags.AddInt("seed", &seed, "seed for weights and data");
  flags.AddList("threads", &threads, "thread counts to measure");
  flags.AddString("net", &net,
                  "paper (6@7x7/3 pool, 12@4x4 pool, 216), nips (16@8x8/4, "
                  "32@4x4/2, 256) or nature (32@8x8/4, 64@4x4/2, 64@3x3, 512)");
  flags.AddInt("channels", &channels, "stacked input frames");
  Status s = flags.Parse(args);
  if (flags.help_requested()) {
    std::cout << flags.Usage();
    return 0;
  }
  if (!s.ok() || runs < 1 || batch < 1) {
    std::cerr << (s.ok() ? "--runs and --batch must be >= 1" : s.ToString())
              << "\n";
    return 2;
  }
  const int n = static_cast<int>(batch);
  nn::NetConfig qc = nn::PaperQConfig();
  if (net == "nips") {
    qc.convs = {{16, 8, 4, false}, {32, 4, 2, false}};
    qc.hidden = 256;
  } else if (net == "nature") {
    qc = nn::NatureQConfig();
  } else if (net != "paper") {
    std::cerr << "--net must be paper, nips or nature\n";
    return 2;
  }
  qc.in_channels = static_cast<int>(channels);
  nn::NetConfig pc = qc;
  pc.head = nn::HeadKind::kSigmoid;
  if (!nn::ValidateNetConfig(qc).ok()) {
    std::cerr << nn::ValidateNetConfig(qc) << "\n";
    return 2;
  }
  const int64_t in = qc.input_size();

  std::mt19937_64 rng(DeriveSeed(seed, {1}));
  std::uniform_real_distribution<float> u01(0.0f, 1.0f);
  Batch b;
  b.states.resize(in * n);
  b.next_states.resize(in * n);
  for (float& x : b.states) x = u01(rng);
  for (float& x : b.next_states) x = u01(rng);
  b.rewards.resize(n);
  b.targets.resize(n);
  b.td.resize(n);
  b.actions.resize(n);
  b.done.resize(n);
  for (int i = 0; i < n; ++i) {
    b.rewards[i] = u01(rng) * 4.0f - 1.0f;
    b.actions[i] = static_cast<int32_t>(rng() % qc.num_actions);
    b.done[i] = (rng() % 20) == 0;
  }

  std::printf(
      "xgdrl-bench nn: %s net %s, batch %d, "
      "median of %lld runs\n",
      net.c_str(), qc.ToString().c_str(), n, static_cast<long long>(runs));
  for (const std::string& t : threads) {
    const int num_threads = std::max(1, std::atoi(t.c_str()));
    nn::ThreadPool pool(num_threads);
    auto q = MakeLearner(qc, DeriveSeed(seed, {2}), &pool);
    auto p = MakeLearner(pc, DeriveSeed(seed, {3}), &pool);
    XG_CHECK(q.ok() && p.ok());
    Learner& ql = q.value();
    Learner& pl = p.value();
    if (&t == &threads.front()) {
      std::printf("  (%lld parameters per network)\n",
                  static_cast<long long>(ql.online->num_params()));
    }
    const int r = static_cast<int>(runs);
    const Timing fwd1 =
        Measure(r * 20, [&] { ql.online->Forward(b.states.data(), 1); });
    const Timing fwdn =
        Measure(r, [&] { ql.online->Forward(b.states.data(), n); });
    const Timing qstep = Measure(r, [&] { LearnerStep(ql, b, n); });
    const Timing pstep = Measure(r, [&] { LearnerStep(pl, b, n); });
    const Timing qpstep = Measure(r, [&] {
      LearnerStep(ql, b, n);
      LearnerStep(pl, b, n);
    });
    std::printf(
        "threads=%d wall  forward b1 %.3f ms  forward b%d %.2f ms  "
        "Q step %.2f ms  P step %.2f ms  Q+P step %.2f ms\n",
        num_threads, fwd1.wall_ms, n, fwdn.wall_ms, qstep.wall_ms,
        pstep.wall_ms, qpstep.wall_ms);
    if (num_threads == 1) {
      std::printf(
          "threads=1 cpu   forward b1 %.3f ms  forward b%d %.2f ms  "
          "Q step %.2f ms  P step %.2f ms  Q+P step %.2f ms\n",
          fwd1.cpu_ms, n, fwdn.cpu_ms, qstep.cpu_ms, pstep.cpu_ms,
          qpstep.cpu_ms);
    }
  }
  return 0;
}

}  // namespace
}  // namespace xgdrl

int main(int argc, char** argv) {
  const std::string usage =
      "usage: xgdrl-bench <suite> [flags]\n  suites: nn\n"
      "  xgdrl-bench nn --help for its flags\n";
  if (argc < 2 || std::string(argv[1]) == "--help" ||
      std::string(argv[1]) == "-h") {
    std::cout << usage;
    return argc < 2 ? 2 : 0;
  }
  std::vector<std::string> args(argv + 2, argv + argc);
  if (std::string(argv[1]) == "nn") return xgdrl::RunNn(args);
  std::cerr << "unknown suite '" << argv[1] << "'\n" << usage;
  return 2;
}
