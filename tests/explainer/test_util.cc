#include "tests/explainer/test_util.h"

#include <gtest/gtest.h>

#include <vector>

#include "nn/io/proto_convert.h"
#include "nn/net_config.h"
#include "nn/network.h"
#include "transport/config_loader.h"
#include "transport/frame_codec.h"

namespace xgdrl::explainer::testing {

proto::WeightsUpdate MakeWeights(uint64_t version, uint64_t seed, bool with_p) {
  proto::WeightsUpdate update;
  update.set_version(version);
  update.set_learner_step(version * 10);
  auto q = nn::Network::Create(nn::PaperQConfig(), seed);
  XG_CHECK(q.ok()) << q.status();
  update.set_network(
      nn::WeightsToProto(**q, nn::TensorEncoding::kRawBytes, version)
          .SerializeAsString());
  if (with_p) {
    auto p = nn::Network::Create(nn::PaperPConfig(), seed + 1000);
    XG_CHECK(p.ok()) << p.status();
    update.set_p_network(
        nn::WeightsToProto(**p, nn::TensorEncoding::kRawBytes, version)
            .SerializeAsString());
  }
  return update;
}

proto::FrameSet MakeFrames(int seed) {
  proto::FrameSet set;
  std::vector<uint8_t> pixels(96 * 96);
  for (int f = 0; f < 3; ++f) {
    for (int i = 0; i < 96 * 96; ++i) {
      pixels[i] =
          static_cast<uint8_t>((i * (seed + 3) + f * 17 + i / 96 * 5) & 0xff);
    }
    proto::Frame* frame = set.add_frames();
    XG_CHECK(transport::EncodeGrayFrame(pixels.data(), 96, 96,
                                        proto::FRAME_PNG_GRAY8, 1, frame)
                 .ok());
  }
  set.set_running_return(50.0);
  return set;
}

proto::RunConfig TestConfig() {
  StatusOr<proto::RunConfig> config =
      transport::LoadRunConfigFile("orchestration/configs/smoke.textproto");
  XG_CHECK(config.ok()) << config.status();
  config->mutable_explainer()->set_max_request_bytes(64 * 1024);
  return *config;
}

RunningService::RunningService(const proto::RunConfig& config,
                               const std::string& weights_endpoint,
                               const std::string& run_dir) {
  ExplainerOptions options;
  options.config = config;
  options.endpoint = "tcp://127.0.0.1:*";
  options.weights_endpoint = weights_endpoint;
  options.run_dir = run_dir;
  options.log = &log_;
  auto service = ExplainerService::Create(options, &context_);
  XG_CHECK(service.ok()) << service.status();
  service_ = std::move(service).value();
  thread_ = std::thread([this] {
    Status s = service_->Run([this] { return stop_.load(); });
    XG_CHECK(s.ok()) << s;
  });
}

RunningService::~RunningService() {
  stop_ = true;
  thread_.join();
  service_.reset();
}

}  // namespace xgdrl::explainer::testing
