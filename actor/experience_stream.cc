#include "actor/experience_stream.h"

#include <algorithm>
#include <sstream>

#include "transport/envelope.h"
#include "transport/frame_codec.h"

namespace xgdrl::actor {

using std::chrono::duration_cast;
using std::chrono::milliseconds;

constexpr milliseconds kMaxRetryDelay(100);

ExperienceStream::ExperienceStream(const StreamOptions& options,
                                   transport::Socket* replay, std::ostream* log)
    : options_(options), socket_(replay), log_(log) {
  XG_CHECK(socket_ != nullptr && log_ != nullptr);
  XG_CHECK(options_.chunk_transitions >= 1 && options_.max_unacked_chunks >= 1);
}

StatusOr<uint64_t> ExperienceStream::AddFrame(const uint8_t* pixels) {
  proto::Frame frame;
  XG_RETURN_IF_ERROR(transport::EncodeGrayFrame(
      pixels, options_.frame_size, options_.frame_size, options_.encoding,
      options_.png_level, &frame));
  const uint64_t id = next_frame_id_++;
  frame.set_frame_id(id);
  frames_.emplace(id, std::move(frame));
  ++counters_.frames;
  return id;
}

Status ExperienceStream::AddTransition(const proto::Transition& transition) {
  XG_CHECK(!full()) << "AddTransition on a full stream";
  for (const auto* ids :
       {&transition.obs_frame_ids(), &transition.next_obs_frame_ids()}) {
    for (uint64_t id : *ids) {
      if (frames_.count(id) == 0) {
        return InvalidArgumentError("transition refers to frame " +
                                    std::to_string(id) +
                                    ", which this stream does not hold");
      }
    }
  }
  pending_.push_back(transition);
  ++counters_.transitions;
  if (pending_.size() >= options_.chunk_transitions) Seal();
  return Status::Ok();
}

void ExperienceStream::Flush() {
  XG_CHECK(!full()) << "Flush on a full stream";
  if (!pending_.empty()) Seal();
}

void ExperienceStream::BeginDrain() {
  draining_ = true;
  probing_ = false;
  hold_until_ = {};
  Rewind(0);
}

void ExperienceStream::Seal() {
  HeldChunk held;
  held.sequence = next_sequence_++;
  held.transitions = static_cast<uint32_t>(pending_.size());
  proto::TransitionChunk* chunk = held.envelope.mutable_transition_chunk();
  chunk->set_actor_id(options_.actor_id);
  chunk->set_incarnation(options_.incarnation);
  chunk->set_sequence(held.sequence);
  std::vector<uint64_t> used;
  for (proto::Transition& t : pending_) {
    used.insert(used.end(), t.obs_frame_ids().begin(), t.obs_frame_ids().end());
    used.insert(used.end(), t.next_obs_frame_ids().begin(),
                t.next_obs_frame_ids().end());
  }
  std::sort(used.begin(), used.end());
  used.erase(std::unique(used.begin(), used.end()), used.end());
  for (uint64_t id : used) *chunk->add_frames() = frames_.at(id);
  // Later transitions start from the state after the last one's s (one
  // step later: with multi-step returns that is older than its s'), so
  // frames older than the last s will never be referenced again.
  const auto& last_obs = pending_.back().obs_frame_ids();
  if (!last_obs.empty()) {
    const uint64_t keep_from =
        *std::min_element(last_obs.begin(), last_obs.end());
    frames_.erase(frames_.begin(), frames_.lower_bound(keep_from));
  }
  for (proto::Transition& t : pending_) {
    *chunk->add_transitions() = std::move(t);
  }
  pending_.clear();
  ++counters_.chunks_sealed;
  counters_.transitions_sealed += held.transitions;
  held_.push_back(std::move(held));
}

uint64_t ExperienceStream::held_transitions() const {
  uint64_t n = 0;
  for (const HeldChunk& h : held_) n += h.transitions;
  return n;
}

std::string ExperienceStream::DescribeUnacked() const {
  if (idle()) return "none";
  std::ostringstream out;
  out << held_.size() << " chunks";
  if (!held_.empty()) {
    out << " (sequences " << held_.front().sequence << ".."
        << held_.back().sequence << ", " << held_transitions()
        << " transitions)";
  }
  out << " and " << pending_.size() << " buffered transitions";
  return out.str();
}

void ExperienceStream::Rewind(size_t index) {
  next_send_ = std::min(index, held_.size());
  for (size_t i = next_send_; i < held_.size(); ++i) held_[i].sent_at.reset();
  round_first_request_id_ = next_request_id_;
}

void ExperienceStream::Renumber(uint64_t first_sequence) {
  for (size_t i = 0; i < held_.size(); ++i) {
    held_[i].sequence = first_sequence + i;
    held_[i].envelope.mutable_transition_chunk()->set_sequence(
        held_[i].sequence);
  }
  next_sequence_ = first_sequence + held_.size();
}

void ExperienceStream::HandleAck(const proto::ChunkAck& ack,
                                 uint64_t request_id, Clock::time_point now) {
  if (ack.actor_id() != options_.actor_id ||
      ack.incarnation() != options_.incarnation) {
    *log_ << "ignoring an ack for stream (" << ack.actor_id() << ", "
          << ack.incarnation() << ")" << std::endl;
    return;
  }
  // Go-back requests answer sends of an earlier round: already handled.
  const bool stale = request_id < round_first_request_id_;
  switch (ack.result()) {
    case proto::ChunkAck::STORED:
    case proto::ChunkAck::DUPLICATE: {
      if (ack.result() == proto::ChunkAck::DUPLICATE) {
        ++counters_.duplicate_acks;
      }
      // The replay stores in sequence order: everything up to this one is in.
      size_t popped = 0;
      while (!held_.empty() && held_.front().sequence <= ack.sequence()) {
        ++counters_.chunks_acked;
        counters_.transitions_acked += held_.front().transitions;
        held_.pop_front();
        ++popped;
      }
      next_send_ = next_send_ > popped ? next_send_ - popped : 0;
      if (popped > 0) {
        probing_ = false;
        retry_streak_ = 0;
      }
      return;
    }
    case proto::ChunkAck::RETRY_LATER: {
      ++counters_.retry_later;
      if (stale || held_.empty() || ack.sequence() < held_.front().sequence) {
        return;
      }
      Rewind(ack.sequence() - held_.front().sequence);
      // Probe with one chunk until the replay stores again, backing off
      // (x2 per refusal, at most kMaxRetryDelay) so a waiting actor is cheap.
      probing_ = true;
      const milliseconds delay =
          std::min(kMaxRetryDelay, milliseconds(ack.retry_after_ms()) *
                                       (1 << std::min(retry_streak_, 4u)));
      ++retry_streak_;
      hold_until_ = now + delay;
      return;
    }
    case proto::ChunkAck::OUT_OF_ORDER: {
      ++counters_.out_of_order;
      if (stale || held_.empty()) return;
      const uint64_t expected = ack.expected_sequence();
      const uint64_t first = held_.front().sequence;
      const uint64_t last = held_.back().sequence;
      if (expected >= first && expected <= last) {
        Rewind(expected - first);
        return;
      }
      if (expected < first) {
        counters_.chunks_lost_by_replay += first - expected;
        *log_ << "the replay expects sequence " << expected << " but chunks "
              << expected << ".." << first - 1
              << " were acknowledged before (the replay restarted without "
                 "them); renumbering the "
              << held_.size() << " held chunks from " << expected << std::endl;
      } else {
        *log_ << "the replay expects sequence " << expected
              << ", beyond the last sealed chunk " << last
              << " (another process used actor " << options_.actor_id
              << " incarnation " << options_.incarnation
              << "?); renumbering the " << held_.size() << " held chunks"
              << std::endl;
      }
      Renumber(expected);
      Rewind(0);
      return;
    }
    default:
      *log_ << "ignoring a chunk ack with result " << ack.result() << std::endl;
  }
}

Status ExperienceStream::HandleReply(const proto::Envelope& reply,
                                     Clock::time_point now) {
  if (reply.has_chunk_ack()) {
    HandleAck(reply.chunk_ack(), reply.request_id(), now);
    return Status::Ok();
  }
  if (reply.has_error()) {
    return transport::StatusFromErrorReply(reply.error())
        .WithContext("the replay rejected request " +
                     std::to_string(reply.request_id()));
  }
  *log_ << "ignoring an unexpected reply from the replay: body "
        << reply.body_case() << std::endl;
  return Status::Ok();
}

Status ExperienceStream::SendDue(Clock::time_point now) {
  if (!held_.empty() && next_send_ > 0 && held_.front().sent_at &&
      now - *held_.front().sent_at >= options_.ack_timeout) {
    ++counters_.ack_timeouts;
    *log_ << "no ack for chunk " << held_.front().sequence << " within "
          << options_.ack_timeout.count() << " ms; resending " << held_.size()
          << " chunks from it" << std::endl;
    Rewind(0);
  }
  if (now < hold_until_) return Status::Ok();
  while (next_send_ < held_.size() && !(probing_ && next_send_ > 0)) {
    HeldChunk& held = held_[next_send_];
    held.envelope.set_request_id(next_request_id_);
    proto::TransitionChunk* chunk = held.envelope.mutable_transition_chunk();
    chunk->set_first_unacked_sequence(held_.front().sequence);
    chunk->set_draining(draining_);
    const std::string payload = transport::EncodeEnvelope(held.envelope);
    Status s = socket_->Send(payload);
    if (s.code() == StatusCode::kUnavailable ||
        s.code() == StatusCode::kCancelled) {
      // Queue full (replay away) or a signal: the next Pump tries again.
      return Status::Ok();
    }
    XG_RETURN_IF_ERROR(s);
    ++next_request_id_;
    ++counters_.sends;
    counters_.bytes_sent += payload.size();
    if (held.sends++ > 0) ++counters_.resends;
    held.sent_at = now;
    ++next_send_;
  }
  return Status::Ok();
}

Status ExperienceStream::Pump(milliseconds wait) {
  Clock::time_point now = Clock::now();
  // Wake up early for a due resend or the end of a RETRY_LATER hold.
  if (!held_.empty()) {
    Clock::time_point wake = now + wait;
    if (next_send_ < held_.size()) wake = std::min(wake, hold_until_);
    if (held_.front().sent_at) {
      wake = std::min(wake, *held_.front().sent_at + options_.ack_timeout);
    }
    wait = std::max(milliseconds(0), duration_cast<milliseconds>(wake - now));
  }
  milliseconds timeout = wait;
  while (true) {
    StatusOr<proto::Envelope> reply =
        transport::ReceiveEnvelope(socket_, timeout, options_.max_reply_bytes);
    if (!reply.ok()) {
      const StatusCode code = reply.status().code();
      if (code == StatusCode::kDeadlineExceeded ||
          code == StatusCode::kCancelled) {
        break;
      }
      if (code == StatusCode::kInvalidArgument) {
        *log_ << "dropping a malformed reply from the replay: "
              << reply.status() << std::endl;
        continue;
      }
      return reply.status();
    }
    XG_RETURN_IF_ERROR(HandleReply(*reply, Clock::now()));
    timeout = milliseconds(0);
  }
  return SendDue(Clock::now());
}

}  // namespace xgdrl::actor
