#include "learner/batch_decoder.h"

#include <cmath>
#include <cstring>
#include <string>

#include "transport/frame_codec.h"

namespace xgdrl::learner {

BatchDecoder::BatchDecoder(uint32_t frame_stack, uint32_t frame_size,
                           int num_actions, nn::ThreadPool* pool)
    : stack_(frame_stack),
      size_(frame_size),
      num_actions_(num_actions),
      pool_(pool),
      frame_floats_(int64_t{frame_size} * frame_size),
      state_floats_(int64_t{frame_stack} * frame_size * frame_size) {
  const int threads = pool_ != nullptr ? pool_->num_threads() : 1;
  scratch_.resize(threads);
  thread_status_.resize(threads);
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
  if (!std::isfinite(item.reward())) {
    return InvalidArgumentError("non-finite reward");
  }
  if (!std::isfinite(item.importance_weight()) ||
      item.importance_weight() < 0) {
    return InvalidArgumentError("bad importance weight");
  }
  return Status::Ok();
}

Status BatchDecoder::DecodeFrames(const proto::SampleBatch& batch) {
  const int num_frames = batch.frames_size();
  frames_.resize(static_cast<size_t>(num_frames) * frame_floats_);
  // PNG inflate dominates; frames are independent, so split them.
  auto decode = [&](int begin, int end, int thread) {
    std::vector<uint8_t>& pixels = scratch_[thread];
    Status& status = thread_status_[thread];
    status = Status::Ok();
    constexpr float kScale = 1.0f / 255.0f;
    for (int f = begin; f < end && status.ok(); ++f) {
      status =
          transport::DecodeGrayFrame(batch.frames(f), size_, size_, &pixels);
      if (!status.ok()) break;
      float* dst = frames_.data() + f * frame_floats_;
      for (int64_t p = 0; p < frame_floats_; ++p) dst[p] = pixels[p] * kScale;
    }
  };
  if (pool_ != nullptr) {
    for (Status& s : thread_status_) s = Status::Ok();
    pool_->ParallelRange(num_frames, decode);
  } else {
    decode(0, num_frames, 0);
  }
  for (const Status& s : thread_status_) XG_RETURN_IF_ERROR(s);
  return Status::Ok();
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
  out->states.resize(static_cast<size_t>(n) * state_floats_);
  out->next_states.resize(static_cast<size_t>(n) * state_floats_);
  const size_t frame_bytes = frame_floats_ * sizeof(float);
  for (int i = 0; i < n; ++i) {
    const proto::SampledItem& item = batch.items(i);
    s.keys[i] = item.key();
    s.actions[i] = static_cast<int32_t>(item.action());
    s.rewards[i] = item.reward();
    s.terminal[i] = item.terminal();
    s.truncated[i] = item.truncated();
    s.lap_finished[i] = item.lap_finished();
    s.importance_weights[i] = item.importance_weight();
    float* state = out->states.data() + i * state_floats_;
    float* next = out->next_states.data() + i * state_floats_;
    for (uint32_t k = 0; k < stack_; ++k) {
      std::memcpy(state + k * frame_floats_,
                  frames_.data() + item.obs_frame_indices(k) * frame_floats_,
                  frame_bytes);
      std::memcpy(
          next + k * frame_floats_,
          frames_.data() + item.next_obs_frame_indices(k) * frame_floats_,
          frame_bytes);
    }
  }
  out->table_size = batch.table_size();
  out->distinct_frames = batch.frames_size();
  return Status::Ok();
}

}  // namespace xgdrl::learner
