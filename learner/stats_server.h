// The learner's ROUTER for actor reports (Endpoints.learner_stats):
//   EpisodeStats   -> ControlAck ("counted" or "duplicate")
//   ResourceReport -> ControlAck
//   Control CHECKPOINT / SHUTDOWN -> ControlAck (the learner acts on them)
//   anything else, malformed bytes, a wrong protocol version or an invalid
//   EpisodeStats -> ErrorReply INVALID_ARGUMENT, one logged line; the server
//   keeps serving.
//
// An episode is counted once per (actor_id, incarnation, episode): an actor
// that resends a report after a timeout is acknowledged but not recounted.
// A report more than kMaxEpisodeGap episodes ahead of its stream's next one
// is refused (OUT_OF_RANGE), so one forged report cannot block the stream's
// later episodes. At most kMaxStreams streams are tracked; a new one makes
// the least recently seen be forgotten.
//
// Single-threaded: call HandleReadable() when socket() is readable (it drains
// every queued message without blocking). The Context is borrowed.
#ifndef XGDRL_LEARNER_STATS_SERVER_H_
#define XGDRL_LEARNER_STATS_SERVER_H_

#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <ostream>
#include <string>
#include <utility>

#include "common/status.h"
#include "proto/wire.pb.h"
#include "transport/socket.h"

namespace xgdrl::learner {

// Range checks of one report (InvalidArgument naming the field).
Status ValidateEpisodeStats(const proto::EpisodeStats& stats);

class StatsServer {
 public:
  static constexpr uint64_t kMaxEpisodeGap = 1024;
  static constexpr size_t kMaxStreams = 4096;

  struct Handlers {
    std::function<void(const proto::EpisodeStats&)> on_episode;
    std::function<void(const proto::ResourceReport&)> on_resources;
    // Returns the ControlAck message (e.g. the checkpoint path) or an error.
    std::function<StatusOr<std::string>(const proto::Control&)> on_control;
  };

  // Binds endpoint ("tcp://127.0.0.1:*" picks a free port).
  static StatusOr<std::unique_ptr<StatsServer>> Create(
      transport::Context* context, const std::string& endpoint,
      Handlers handlers, std::ostream* log);

  transport::Socket* socket() { return &socket_; }
  const std::string& endpoint() const { return endpoint_; }

  void HandleReadable();

  uint64_t rejected() const { return rejected_; }
  uint64_t duplicates() const { return duplicates_; }

 private:
  StatsServer(transport::Socket socket, std::string endpoint, Handlers handlers,
              std::ostream* log)
      : socket_(std::move(socket)),
        endpoint_(std::move(endpoint)),
        handlers_(std::move(handlers)),
        log_(log) {}
  proto::Envelope Dispatch(const proto::Envelope& request);
  void Reply(const std::string& identity, const proto::Envelope& reply);

  transport::Socket socket_;
  std::string endpoint_;
  Handlers handlers_;
  std::ostream* log_;
  struct StreamEpisodes {
    uint64_t next = 0;       // highest episode counted, plus one
    uint64_t last_seen = 0;  // clock_ at its latest report
  };
  // Per (actor_id, incarnation).
  std::map<std::pair<uint32_t, uint64_t>, StreamEpisodes> streams_;
  uint64_t clock_ = 0;
  uint64_t rejected_ = 0;
  uint64_t duplicates_ = 0;
};

}  // namespace xgdrl::learner

#endif  // XGDRL_LEARNER_STATS_SERVER_H_
