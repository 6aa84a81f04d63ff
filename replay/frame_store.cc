#include "replay/frame_store.h"

#include <algorithm>

#include "common/check.h"
#include "common/seed.h"

namespace xgdrl::replay {

size_t StreamKeyHash::operator()(const StreamKey& k) const {
  return MixSeed(k.incarnation ^ MixSeed(k.actor_id));
}

size_t FrameStore::IdKeyHash::operator()(const IdKey& k) const {
  return MixSeed(k.frame_id ^ StreamKeyHash()(k.stream));
}

uint64_t FrameStore::Intern(const StreamKey& stream, proto::Frame frame) {
  const IdKey id{stream, frame.frame_id()};
  auto it = by_id_.find(id);
  if (it != by_id_.end()) return it->second;
  const uint64_t handle = next_handle_++;
  payload_bytes_ += frame.data().size();
  frames_.emplace(handle, StoredFrame{stream, std::move(frame), 0});
  by_id_.emplace(id, handle);
  return handle;
}

void FrameStore::InsertWithHandle(uint64_t handle, const StreamKey& stream,
                                  proto::Frame frame) {
  XG_CHECK(frames_.count(handle) == 0)
      << "frame handle " << handle << " reused";
  const IdKey id{stream, frame.frame_id()};
  payload_bytes_ += frame.data().size();
  frames_.emplace(handle, StoredFrame{stream, std::move(frame), 0});
  by_id_[id] = handle;
  next_handle_ = std::max(next_handle_, handle + 1);
}

uint64_t FrameStore::Find(const StreamKey& stream, uint64_t frame_id) const {
  auto it = by_id_.find(IdKey{stream, frame_id});
  return it == by_id_.end() ? 0 : it->second;
}

void FrameStore::Ref(uint64_t handle) {
  auto it = frames_.find(handle);
  XG_CHECK(it != frames_.end()) << "unknown frame handle " << handle;
  ++it->second.refs;
}

void FrameStore::Unref(uint64_t handle) {
  auto it = frames_.find(handle);
  XG_CHECK(it != frames_.end()) << "unknown frame handle " << handle;
  XG_CHECK(it->second.refs > 0) << "frame " << handle << " over-released";
  if (--it->second.refs == 0) Erase(handle);
}

void FrameStore::DropUnreferenced(uint64_t handle) {
  auto it = frames_.find(handle);
  if (it != frames_.end() && it->second.refs == 0) Erase(handle);
}

void FrameStore::Erase(uint64_t handle) {
  auto it = frames_.find(handle);
  payload_bytes_ -= it->second.frame.data().size();
  by_id_.erase(IdKey{it->second.stream, it->second.frame.frame_id()});
  frames_.erase(it);
}

const FrameStore::StoredFrame& FrameStore::Get(uint64_t handle) const {
  auto it = frames_.find(handle);
  XG_CHECK(it != frames_.end()) << "unknown frame handle " << handle;
  return it->second;
}

uint64_t FrameStore::stored_bytes() const {
  // Two hash nodes (~64 B each), the StoredFrame with its proto::Frame
  // (~80 B) and the std::string heap block header per frame.
  constexpr uint64_t kPerFrameOverhead = 64 + 64 + sizeof(StoredFrame) + 16;
  return payload_bytes_ + frames_.size() * kPerFrameOverhead;
}

}  // namespace xgdrl::replay
