// Test helper: an actor-side writer that produces self-contained
// TransitionChunks from synthetic episodes, remembering every frame's pixels
// so tests can compare what the replay returns with what was sent.
#ifndef XGDRL_TESTS_REPLAY_CHUNK_BUILDER_H_
#define XGDRL_TESTS_REPLAY_CHUNK_BUILDER_H_

#include <cstdint>
#include <map>
#include <vector>

#include "common/check.h"
#include "proto/wire.pb.h"
#include "transport/frame_codec.h"

namespace xgdrl::replay::testing {

// Deterministic, frame-specific pixels.
inline std::vector<uint8_t> FramePixels(uint64_t frame_id, uint32_t size) {
  std::vector<uint8_t> p(size_t{size} * size);
  for (uint32_t y = 0; y < size; ++y) {
    for (uint32_t x = 0; x < size; ++x) {
      p[y * size + x] =
          static_cast<uint8_t>((x / 4) * 7 + (y / 4) * 13 + frame_id * 29);
    }
  }
  return p;
}

class ChunkBuilder {
 public:
  ChunkBuilder(uint32_t actor_id, uint64_t incarnation, uint32_t stack,
               uint32_t size,
               proto::FrameEncoding encoding = proto::FRAME_PNG_GRAY8)
      : actor_id_(actor_id),
        incarnation_(incarnation),
        stack_(stack),
        size_(size),
        encoding_(encoding) {}

  // One agent step of the current episode; `terminal` ends it.
  void Step(uint32_t action, float reward, bool terminal) {
    if (window_.empty()) window_.assign(stack_, NewFrame());
    std::vector<uint64_t> next(window_.begin() + 1, window_.end());
    next.push_back(NewFrame());
    proto::Transition* t = pending_.add_transitions();
    for (uint64_t id : window_) t->add_obs_frame_ids(id);
    for (uint64_t id : next) t->add_next_obs_frame_ids(id);
    t->set_action(action);
    t->set_reward(reward);
    t->set_terminal(terminal);
    t->set_episode(episode_);
    t->set_step(step_++);
    window_ = terminal ? std::vector<uint64_t>() : next;
    if (terminal) {
      ++episode_;
      step_ = 0;
    }
  }

  // The steps since the last call, with every frame they refer to.
  proto::TransitionChunk TakeChunk() {
    proto::TransitionChunk chunk = pending_;
    pending_.Clear();
    chunk.set_actor_id(actor_id_);
    chunk.set_incarnation(incarnation_);
    chunk.set_sequence(sequence_++);
    std::map<uint64_t, bool> needed;
    for (const auto& t : chunk.transitions()) {
      for (uint64_t id : t.obs_frame_ids()) needed[id] = true;
      for (uint64_t id : t.next_obs_frame_ids()) needed[id] = true;
    }
    for (const auto& [id, unused] : needed) {
      proto::Frame* f = chunk.add_frames();
      const auto pixels = FramePixels(id, size_);
      XG_CHECK(transport::EncodeGrayFrame(pixels.data(), size_, size_,
                                          encoding_, 3, f)
                   .ok());
      f->set_frame_id(id);
    }
    return chunk;
  }

  // Convenience: `steps` steps (episode ends every `episode_length`).
  proto::TransitionChunk MakeChunk(int steps, int episode_length) {
    for (int i = 0; i < steps; ++i) {
      Step(static_cast<uint32_t>(total_++ % 12), 0.25f * (i % 4),
           static_cast<int>(step_) + 1 == episode_length);
    }
    return TakeChunk();
  }

 private:
  uint64_t NewFrame() { return next_frame_++; }

  uint32_t actor_id_;
  uint64_t incarnation_;
  uint32_t stack_;
  uint32_t size_;
  proto::FrameEncoding encoding_;
  proto::TransitionChunk pending_;
  std::vector<uint64_t> window_;
  uint64_t next_frame_ = 0;
  uint64_t sequence_ = 0;
  uint32_t episode_ = 0;
  uint32_t step_ = 0;
  uint64_t total_ = 0;
};

}  // namespace xgdrl::replay::testing

#endif  // XGDRL_TESTS_REPLAY_CHUNK_BUILDER_H_
