// Test helper: a real replay (Table + ReplayService) served on its own
// thread on a loopback port, so actor code can be tested against the true
// protocol in one process. Stop() joins the thread; the table may be read
// only while stopped.
#ifndef XGDRL_TESTS_ACTOR_REPLAY_THREAD_H_
#define XGDRL_TESTS_ACTOR_REPLAY_THREAD_H_

#include <atomic>
#include <chrono>
#include <memory>
#include <sstream>
#include <string>
#include <thread>

#include "common/check.h"
#include "proto/config.pb.h"
#include "replay/replay_service.h"
#include "replay/table.h"
#include "transport/config_loader.h"
#include "transport/socket.h"

namespace xgdrl::actor::testing {

// The smoke preset (tests run from the source root).
inline proto::RunConfig SmokeConfig() {
  auto config =
      transport::LoadRunConfigFile("orchestration/configs/smoke.textproto");
  XG_CHECK(config.ok()) << config.status();
  return *config;
}

class ReplayThread {
 public:
  // endpoint "tcp://127.0.0.1:*" picks a port; pass endpoint() of a stopped
  // ReplayThread to restart on the same port. `restore`: a checkpoint file
  // to load first.
  ReplayThread(const proto::RunConfig& config, transport::Context* context,
               const std::string& endpoint = "tcp://127.0.0.1:*",
               const std::string& restore = "")
      : table_(std::make_unique<replay::Table>(
            replay::TableOptions::FromConfig(config))) {
    if (!restore.empty()) {
      Status s = table_->RestoreCheckpoint(restore);
      XG_CHECK(s.ok()) << s;
    }
    // ZeroMQ closes a socket asynchronously: the port of a just stopped
    // replay may stay busy for a moment.
    auto service = replay::ReplayService::Create(config.replay(), endpoint,
                                                 table_.get(), context, &log_);
    for (int i = 0; i < 100 && !service.ok(); ++i) {
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
      service = replay::ReplayService::Create(config.replay(), endpoint,
                                              table_.get(), context, &log_);
    }
    XG_CHECK(service.ok()) << service.status();
    service_ = std::move(*service);
    endpoint_ = service_->endpoint();
    thread_ = std::thread([this] {
      Status s = service_->Run([this] { return stop_.load(); });
      XG_CHECK(s.ok()) << s;
    });
  }
  ~ReplayThread() { Stop(); }

  // Joins the serving thread and closes the socket.
  void Stop() {
    if (!thread_.joinable()) return;
    stop_ = true;
    thread_.join();
    service_.reset();
  }

  const std::string& endpoint() const { return endpoint_; }
  // REQUIRES: stopped.
  const replay::Table& table() const {
    XG_CHECK(!thread_.joinable());
    return *table_;
  }
  replay::Table* mutable_table() {  // sampling changes the table's counters
    XG_CHECK(!thread_.joinable());
    return table_.get();
  }

 private:
  std::unique_ptr<replay::Table> table_;
  std::ostringstream log_;
  std::unique_ptr<replay::ReplayService> service_;
  std::string endpoint_;
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

}  // namespace xgdrl::actor::testing

#endif  // XGDRL_TESTS_ACTOR_REPLAY_THREAD_H_
