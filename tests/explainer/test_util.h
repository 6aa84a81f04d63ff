// Shared helpers of the explainer tests: weights built from seeded
// networks, synthetic frames, and a service running on its own thread.
#ifndef XGDRL_TESTS_EXPLAINER_TEST_UTIL_H_
#define XGDRL_TESTS_EXPLAINER_TEST_UTIL_H_

#include <atomic>
#include <memory>
#include <sstream>
#include <string>
#include <thread>

#include "explainer/explainer_service.h"
#include "proto/explain.pb.h"
#include "proto/wire.pb.h"
#include "transport/socket.h"

namespace xgdrl::explainer::testing {

// Q (and P) networks of the paper's shape drawn from `seed`, serialized as
// the learner does (learner/weights_publisher.h).
proto::WeightsUpdate MakeWeights(uint64_t version, uint64_t seed,
                                 bool with_p = true);

// A deterministic 96x96 gray pattern per index, PNG-encoded.
proto::FrameSet MakeFrames(int seed);

// The smoke config with the explainer defaults.
proto::RunConfig TestConfig();

class RunningService {
 public:
  // Binds tcp://127.0.0.1:* and serves on a thread until destroyed.
  RunningService(const proto::RunConfig& config,
                 const std::string& weights_endpoint,
                 const std::string& run_dir = "");
  ~RunningService();
  const std::string& endpoint() const { return service_->endpoint(); }
  std::string log() const { return log_.str(); }
  transport::Context* context() { return &context_; }

 private:
  transport::Context context_;
  std::ostringstream log_;  // written through the service's LogSink
  std::unique_ptr<ExplainerService> service_;
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

}  // namespace xgdrl::explainer::testing

#endif  // XGDRL_TESTS_EXPLAINER_TEST_UTIL_H_
