// ExperienceStream: an actor's reliable transition stream to the replay
// (proto/wire.proto, TransitionChunk / ChunkAck, go-back-N).
//
// The actor adds each observed gray frame once (AddFrame numbers them 0, 1,
// 2, ... and encodes them raw or PNG) and transitions that refer to frame
// ids. Every `chunk_transitions` transitions (or on Flush, e.g. at an episode
// end) the stream seals a chunk holding those transitions and every frame
// they refer to, with the next sequence number.
//
// Reliability: a sealed chunk is kept until the replay acknowledges it
// STORED or DUPLICATE. Pump() sends what is not in flight, reads acks and
// resends from the oldest unacknowledged chunk after ack_timeout without an
// ack (lost message, replay restart), after RETRY_LATER (rate limiter; waits
// retry_after_ms, doubled per consecutive refusal up to 100 ms, and sends one
// chunk at a time until one is stored) and on OUT_OF_ORDER (from the expected
// sequence). If the replay expects a sequence this stream no longer holds (it
// restarted and lost acknowledged chunks, or another process used this stream
// id), the held chunks are renumbered from the expected sequence and the loss
// is logged and counted; nothing held is ever dropped.
//
// Bounded memory: at most max_unacked_chunks sealed chunks are held. When
// full() the caller must stop adding transitions and Pump() until it is not
// (the actor stops stepping and waits: backpressure, never a silent drop).
// What is still unacknowledged when the actor exits is reported by
// DescribeUnacked().
//
// The socket is a DEALER connected to the replay, borrowed (must outlive the
// stream) and used only by the stream. `log` gets one line per protocol
// event worth knowing (resends, renumbering); not owned. Not thread-safe.
#ifndef XGDRL_ACTOR_EXPERIENCE_STREAM_H_
#define XGDRL_ACTOR_EXPERIENCE_STREAM_H_

#include <chrono>
#include <cstdint>
#include <deque>
#include <map>
#include <optional>
#include <ostream>
#include <string>
#include <vector>

#include "common/state_spec.h"
#include "common/status.h"
#include "proto/wire.pb.h"
#include "transport/socket.h"

namespace xgdrl::actor {

struct StreamOptions {
  uint32_t actor_id = 0;
  uint64_t incarnation = 0;
  uint32_t chunk_transitions = 50;
  uint32_t max_unacked_chunks = 8;
  std::chrono::milliseconds ack_timeout{2000};
  // Frames are frame_size x frame_size gray (the StateSpec's).
  uint32_t frame_size = StateSpec{}.frame_size;
  proto::FrameEncoding encoding = proto::FRAME_PNG_GRAY8;
  int png_level = 6;
  size_t max_reply_bytes = 1 << 20;
};

struct StreamCounters {
  uint64_t frames = 0;       // frames added
  uint64_t transitions = 0;  // transitions added
  uint64_t chunks_sealed = 0;
  uint64_t transitions_sealed = 0;
  uint64_t chunks_acked = 0;  // STORED or DUPLICATE
  uint64_t transitions_acked = 0;
  uint64_t duplicate_acks = 0;
  uint64_t sends = 0;  // chunk messages sent, resends included
  uint64_t resends = 0;
  uint64_t ack_timeouts = 0;
  uint64_t retry_later = 0;
  uint64_t out_of_order = 0;
  // Chunks the replay had acknowledged but no longer had (see renumbering).
  uint64_t chunks_lost_by_replay = 0;
  uint64_t bytes_sent = 0;
};

class ExperienceStream {
 public:
  using Clock = std::chrono::steady_clock;

  ExperienceStream(const StreamOptions& options, transport::Socket* replay,
                   std::ostream* log);

  // Encodes frame_size^2 row-major gray pixels as the next frame; returns
  // its id. Errors come from the encoder.
  StatusOr<uint64_t> AddFrame(const uint8_t* pixels);

  // Queues a transition whose frame ids were returned by AddFrame (checked:
  // InvalidArgument otherwise). Seals a chunk when chunk_transitions are
  // buffered. REQUIRES: !full().
  Status AddTransition(const proto::Transition& transition);

  // Seals the buffered transitions (if any) into a chunk. REQUIRES: !full().
  void Flush();
  // The actor is stopping: from now on every chunk is sent as draining
  // (TransitionChunk.draining: the replay stores it past its rate limiter),
  // any RETRY_LATER back-off ends, and every held chunk is sent again.
  void BeginDrain();

  // True when max_unacked_chunks chunks are held: add nothing until Pump()
  // made room.
  bool full() const { return held_.size() >= options_.max_unacked_chunks; }
  // Nothing sealed is waiting for an ack and nothing is buffered.
  bool idle() const { return held_.empty() && pending_.empty(); }

  // Receives the acks that arrive within `wait` (0: only what is queued),
  // then resends and sends as the protocol allows. Errors: a socket failure
  // other than a timeout, or an ErrorReply from the replay (a chunk it
  // rejects as malformed would be rejected forever: the actor must stop).
  Status Pump(std::chrono::milliseconds wait);

  const StreamCounters& counters() const { return counters_; }
  uint64_t held_transitions() const;
  uint64_t buffered_transitions() const { return pending_.size(); }
  // "none", or "3 chunks (sequences 12..14, 150 transitions) and 7 buffered
  // transitions not acknowledged by the replay".
  std::string DescribeUnacked() const;

 private:
  struct HeldChunk {
    proto::Envelope envelope;  // transition_chunk set; request_id per send
    uint64_t sequence = 0;
    uint32_t transitions = 0;
    std::optional<Clock::time_point> sent_at;  // in the current round
    uint32_t sends = 0;
  };

  void Seal();
  Status HandleReply(const proto::Envelope& reply, Clock::time_point now);
  void HandleAck(const proto::ChunkAck& ack, uint64_t request_id,
                 Clock::time_point now);
  // Go back: the next send is held_[index]; replies to earlier sends that
  // ask for a go-back are ignored from now on.
  void Rewind(size_t index);
  void Renumber(uint64_t first_sequence);
  Status SendDue(Clock::time_point now);

  StreamOptions options_;
  transport::Socket* socket_;
  std::ostream* log_;
  StreamCounters counters_;

  uint64_t next_frame_id_ = 0;
  std::map<uint64_t, proto::Frame> frames_;  // frames the buffer may use
  std::vector<proto::Transition> pending_;   // not yet sealed
  std::deque<HeldChunk> held_;               // sealed, unacknowledged
  uint64_t next_sequence_ = 0;
  size_t next_send_ = 0;  // index into held_ of the next chunk to send
  uint64_t next_request_id_ = 1;
  uint64_t round_first_request_id_ = 1;
  Clock::time_point hold_until_{};  // RETRY_LATER back-off
  bool probing_ = false;       // after RETRY_LATER: one chunk in flight at most
  bool draining_ = false;      // BeginDrain was called
  uint32_t retry_streak_ = 0;  // RETRY_LATER replies since the last store
};

}  // namespace xgdrl::actor

#endif  // XGDRL_ACTOR_EXPERIENCE_STREAM_H_
