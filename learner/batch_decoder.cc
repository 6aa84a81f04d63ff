#include "learner/batch_decoder.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <string>

#include "transport/frame_codec.h"

namespace xgdrl::learner {

BatchDecoder::BatchDecoder(const StateSpec& spec, nn::ThreadPool* pool,
                           int cache_frames)
    : stack_(static_cast<uint32_t>(spec.frame_stack)),
      size_(static_cast<uint32_t>(spec.frame_size)),
      num_actions_(spec.num_actions),
      pool_(pool),
      frame_pixels_(spec.frame_pixels()),
      state_pixels_(spec.input_size()) {
  const int threads = pool_ != nullptr ? pool_->num_threads() : 1;
  thread_status_.resize(threads);
  slots_.resize(std::max(1, cache_frames));
}

int BatchDecoder::TakeVictim() {
  // Slots of the current batch are never evicted: the cache holds at least
  // twice a batch's frames, so this loop ends.
  while (slots_[next_victim_].valid &&
         slots_[next_victim_].stamp == generation_) {
    next_victim_ = (next_victim_ + 1) % static_cast<int>(slots_.size());
  }
  const int victim = next_victim_;
  next_victim_ = (next_victim_ + 1) % static_cast<int>(slots_.size());
  Slot& slot = slots_[victim];
  if (slot.valid) index_.erase(slot.handle);
  slot.valid = false;
  return victim;
}

Status BatchDecoder::CheckItem(const proto::SampledItem& item,
                               int num_frames) const {
  if (item.obs_frame_indices_size() != static_cast<int>(stack_) ||
      item.next_obs_frame_indices_size() != static_cast<int>(stack_)) {
    return InvalidArgumentError(
        "item " + std::to_string(item.key()) + " has stacks of " +
        std::to_string(item.obs_frame_indices_size()) + "/" +
        std::to_string(item.next_obs_frame_indices_size()) +
        " frames, expected " + std::to_string(stack_));
  }
  for (uint32_t idx : item.obs_frame_indices()) {
    if (idx >= static_cast<uint32_t>(num_frames)) {
      return InvalidArgumentError("frame index out of range");
    }
  }
  for (uint32_t idx : item.next_obs_frame_indices()) {
    if (idx >= static_cast<uint32_t>(num_frames)) {
      return InvalidArgumentError("frame index out of range");
    }
  }
  if (item.action() >= static_cast<uint32_t>(num_actions_)) {
    return InvalidArgumentError("action " + std::to_string(item.action()) +
                                " >= " + std::to_string(num_actions_));
  }
  if (item.bootstrap_steps() > 64) {
    return InvalidArgumentError("bootstrap_steps above 64");
  }
  if (!std::isfinite(item.reward())) {
    return InvalidArgumentError("non-finite reward");
  }
  if ((item.has_lap_left() &&
       !(item.lap_left() >= 0.0f && item.lap_left() <= 1.0f)) ||
      (item.has_next_lap_left() &&
       !(item.next_lap_left() >= 0.0f && item.next_lap_left() <= 1.0f))) {
    return InvalidArgumentError("lap_left outside [0, 1]");
  }
  if (!std::isfinite(item.importance_weight()) ||
      item.importance_weight() < 0) {
    return InvalidArgumentError("bad importance weight");
  }
  return Status::Ok();
}

Status BatchDecoder::DecodeFrames(const proto::SampleBatch& batch) {
  const int num_frames = batch.frames_size();
  if (static_cast<int>(slots_.size()) < 2 * num_frames) {
    // Growing invalidates nothing: slots keep their contents and indices.
    slots_.resize(2 * num_frames);
  }
  ++generation_;
  frame_slot_.assign(num_frames, -1);
  misses_list_.clear();
  for (int f = 0; f < num_frames; ++f) {
    const proto::Frame& frame = batch.frames(f);
    auto it = index_.find(frame.frame_id());
    if (it != index_.end()) {
      Slot& slot = slots_[it->second];
      if (slot.encoding == frame.encoding() && slot.encoded == frame.data()) {
        slot.stamp = generation_;
        frame_slot_[f] = it->second;
        ++hits_;
        continue;
      }
      slot.valid = false;  // same handle, other bytes: a restarted replay
      index_.erase(it);
    }
    // A handle twice in one batch would be a replay bug; decode both.
    const int victim = TakeVictim();
    Slot& slot = slots_[victim];
    slot.stamp = generation_;
    slot.handle = frame.frame_id();
    frame_slot_[f] = victim;
    misses_list_.push_back(f);
  }
  misses_ += misses_list_.size();
  // PNG inflate dominates; misses are independent, so split them.
  auto decode = [&](int begin, int end, int thread) {
    Status& status = thread_status_[thread];
    for (int m = begin; m < end && status.ok(); ++m) {
      const int f = misses_list_[m];
      status = transport::DecodeGrayFrame(batch.frames(f), size_, size_,
                                          &slots_[frame_slot_[f]].pixels);
    }
  };
  for (Status& s : thread_status_) s = Status::Ok();
  const int count = static_cast<int>(misses_list_.size());
  if (pool_ != nullptr) {
    pool_->ParallelRange(count, decode);
  } else {
    decode(0, count, 0);
  }
  Status result = Status::Ok();
  for (const Status& s : thread_status_) {
    if (result.ok() && !s.ok()) result = s;
  }
  // Only successfully decoded frames enter the index.
  for (int f : misses_list_) {
    Slot& slot = slots_[frame_slot_[f]];
    if (!result.ok()) continue;
    slot.valid = true;
    slot.encoding = batch.frames(f).encoding();
    slot.encoded = batch.frames(f).data();
    index_[slot.handle] = frame_slot_[f];
  }
  return result;
}

Status BatchDecoder::Decode(const proto::SampleBatch& batch,
                            DecodedBatch* out) {
  const int n = batch.items_size();
  if (n < 1) return InvalidArgumentError("sample batch has no items");
  for (const proto::SampledItem& item : batch.items()) {
    XG_RETURN_IF_ERROR(CheckItem(item, batch.frames_size()));
  }
  XG_RETURN_IF_ERROR(DecodeFrames(batch));

  BatchScalars& s = out->scalars;
  s.Resize(n);
  out->states.resize(static_cast<size_t>(n) * state_pixels_);
  out->next_states.resize(static_cast<size_t>(n) * state_pixels_);
  for (int i = 0; i < n; ++i) {
    const proto::SampledItem& item = batch.items(i);
    s.keys[i] = item.key();
    s.actions[i] = static_cast<int32_t>(item.action());
    s.rewards[i] = item.reward();
    s.terminal[i] = item.terminal();
    s.truncated[i] = item.truncated();
    s.lap_finished[i] = item.lap_finished();
    s.importance_weights[i] = item.importance_weight();
    s.steps[i] = item.step();
    s.bootstrap_steps[i] = std::max<uint32_t>(1, item.bootstrap_steps());
    s.lap_left[i] = item.has_lap_left() ? item.lap_left() : -1.0f;
    s.next_lap_left[i] =
        item.has_next_lap_left() ? item.next_lap_left() : -1.0f;
    uint8_t* state = out->states.data() + i * state_pixels_;
    uint8_t* next = out->next_states.data() + i * state_pixels_;
    for (uint32_t k = 0; k < stack_; ++k) {
      std::memcpy(state + k * frame_pixels_,
                  slots_[frame_slot_[item.obs_frame_indices(k)]].pixels.data(),
                  frame_pixels_);
      std::memcpy(
          next + k * frame_pixels_,
          slots_[frame_slot_[item.next_obs_frame_indices(k)]].pixels.data(),
          frame_pixels_);
    }
  }
  out->table_size = batch.table_size();
  out->distinct_frames = batch.frames_size();
  return Status::Ok();
}

}  // namespace xgdrl::learner
