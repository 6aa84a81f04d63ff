// xgdrl-explainer-bench: latency of "why" queries under concurrent clients.
// Starts an in-process explainer on loopback TCP with seeded paper-shaped Q
// and P networks (or targets --endpoint), runs --clients threads that each
// send --queries why requests about three client PNG frames, and prints the
// median, p90, p99 and max latency and the throughput.
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <iostream>
#include <sstream>
#include <thread>
#include <vector>

#include "common/flags.h"
#include "common/tool_main.h"
#include "explainer/client.h"
#include "explainer/explainer_service.h"
#include "nn/io/proto_convert.h"
#include "nn/net_config.h"
#include "nn/network.h"
#include "transport/config_loader.h"
#include "transport/curve.h"
#include "transport/frame_codec.h"

namespace xgdrl::explainer {
namespace {

using Clock = std::chrono::steady_clock;

Status Main(int argc, char** argv) {
  FlagSet flags("xgdrl-explainer-bench",
                "Why-query latency under concurrent clients.");
  int64_t clients = 4, queries = 250, seed = 1;
  bool curve = false;
  std::string endpoint, config_path = "orchestration/configs/paper.textproto";
  flags.AddBool("curve", &curve,
                "in-process service: CURVE-encrypted and authenticated "
                "sockets, as run_local_cluster.sh --secure");
  flags.AddInt("clients", &clients, "concurrent client threads");
  flags.AddInt("queries", &queries, "why queries per client");
  flags.AddInt("seed", &seed, "network seed (in-process service)");
  flags.AddString("endpoint", &endpoint,
                  "query a running explainer instead of an in-process one");
  flags.AddString("config", &config_path,
                  "in-process service: its run configuration (a paper-shaped "
                  "state: 3 frames of 96x96, 12 actions)");
  XG_RETURN_IF_ERROR(flags.Parse(argc, argv));
  if (flags.help_requested()) {
    std::cout << flags.Usage();
    return Status::Ok();
  }
  if (clients < 1 || queries < 1) {
    return InvalidArgumentError("--clients and --queries must be >= 1");
  }
  transport::Context context;
  if (curve) {
    if (!endpoint.empty()) {
      return InvalidArgumentError("--curve is for the in-process service");
    }
    XG_ASSIGN_OR_RETURN(transport::CurveSettings keys,
                        transport::EphemeralCurveSettings());
    XG_RETURN_IF_ERROR(context.UseCurve(std::move(keys)));
  }
  std::ostringstream log;
  std::unique_ptr<ExplainerService> service;
  std::atomic<bool> stop{false};
  std::thread server;
  if (endpoint.empty()) {
    ExplainerOptions options;
    XG_ASSIGN_OR_RETURN(options.config,
                        transport::LoadRunConfigFile(config_path));
    options.endpoint = "tcp://127.0.0.1:*";
    options.log = &log;
    XG_ASSIGN_OR_RETURN(service, ExplainerService::Create(options, &context));
    proto::WeightsUpdate update;
    update.set_version(1);
    XG_ASSIGN_OR_RETURN(auto q, nn::Network::Create(nn::PaperQConfig(), seed));
    XG_ASSIGN_OR_RETURN(auto p,
                        nn::Network::Create(nn::PaperPConfig(), seed + 1));
    update.set_network(nn::WeightsToProto(*q).SerializeAsString());
    update.set_p_network(nn::WeightsToProto(*p).SerializeAsString());
    XG_RETURN_IF_ERROR(service->InstallWeights(update));
    endpoint = service->endpoint();
    server = std::thread([&] {
      Status s = service->Run([&] { return stop.load(); });
      if (!s.ok()) std::cerr << "service: " << s << std::endl;
    });
  }

  proto::ExplainRequest request;
  request.set_question(proto::WHY);
  proto::FrameSet* set = request.mutable_state()->mutable_frames();
  set->set_running_return(100);
  std::vector<uint8_t> pixels(96 * 96);
  for (int f = 0; f < 3; ++f) {
    for (size_t i = 0; i < pixels.size(); ++i) {
      pixels[i] = static_cast<uint8_t>((i * 7 + f * 31 + i / 96) & 0xff);
    }
    XG_RETURN_IF_ERROR(transport::EncodeGrayFrame(
        pixels.data(), 96, 96, proto::FRAME_PNG_GRAY8, 1, set->add_frames()));
  }

  std::vector<std::vector<double>> latencies(clients);
  std::atomic<int> failures{0};
  const auto start = Clock::now();
  std::vector<std::thread> threads;
  for (int c = 0; c < clients; ++c) {
    threads.emplace_back([&, c] {
      auto client = ExplainClient::Connect(&context, endpoint);
      if (!client.ok()) {
        failures += static_cast<int>(queries);
        return;
      }
      for (int i = 0; i < queries; ++i) {
        const auto t0 = Clock::now();
        auto e = (*client)->Explain(request, std::chrono::milliseconds(10000));
        const double ms =
            std::chrono::duration<double, std::milli>(Clock::now() - t0)
                .count();
        if (e.ok()) {
          latencies[c].push_back(ms);
        } else {
          ++failures;
        }
      }
    });
  }
  for (std::thread& t : threads) t.join();
  const double wall =
      std::chrono::duration<double>(Clock::now() - start).count();
  stop = true;
  if (server.joinable()) server.join();

  std::vector<double> all;
  for (const auto& l : latencies) all.insert(all.end(), l.begin(), l.end());
  if (all.empty()) return UnavailableError("no query answered");
  std::sort(all.begin(), all.end());
  auto pct = [&](double q) {
    return all[std::min(all.size() - 1, static_cast<size_t>(q * all.size()))];
  };
  std::printf(
      "why latency, %lld clients x %lld queries (%zu answered, %d failed): "
      "median %.2f ms, p90 %.2f ms, p99 %.2f ms, max %.2f ms; %.0f "
      "queries/s\n",
      static_cast<long long>(clients), static_cast<long long>(queries),
      all.size(), failures.load(), pct(0.5), pct(0.9), pct(0.99), all.back(),
      all.size() / wall);
  return Status::Ok();
}

}  // namespace
}  // namespace xgdrl::explainer

int main(int argc, char** argv) {
  return xgdrl::RunToolMain("xgdrl-explainer-bench",
                            [&] { return xgdrl::explainer::Main(argc, argv); });
}
