// Reference-counted storage of encoded observation frames. Each frame of a
// stream (actor_id, incarnation, frame_id) is stored once under a table-wide
// handle; transitions hold references, and a frame is freed when the last
// reference is dropped. Not thread-safe.
#ifndef XGDRL_REPLAY_FRAME_STORE_H_
#define XGDRL_REPLAY_FRAME_STORE_H_

#include <cstddef>
#include <cstdint>
#include <string>
#include <unordered_map>

#include "proto/wire.pb.h"

namespace xgdrl::replay {

struct StreamKey {
  uint32_t actor_id = 0;
  uint64_t incarnation = 0;
  bool operator==(const StreamKey& o) const {
    return actor_id == o.actor_id && incarnation == o.incarnation;
  }
};

struct StreamKeyHash {
  size_t operator()(const StreamKey& k) const;
};

class FrameStore {
 public:
  struct StoredFrame {
    StreamKey stream;
    proto::Frame frame;  // frame.frame_id() is the stream's frame id
    uint32_t refs = 0;
  };

  // Returns the handle of (stream, frame.frame_id()), storing `frame` if it
  // is new (an existing copy wins). The new frame starts with 0 references:
  // call Ref before anything can drop it.
  uint64_t Intern(const StreamKey& stream, proto::Frame frame);
  // Stores a frame under a given handle (checkpoint restore).
  // REQUIRES: handle unused.
  void InsertWithHandle(uint64_t handle, const StreamKey& stream,
                        proto::Frame frame);
  // The handle of (stream, frame_id), or 0 if it is not stored.
  uint64_t Find(const StreamKey& stream, uint64_t frame_id) const;
  void Ref(uint64_t handle);
  // Frees the frame when its count reaches 0.
  void Unref(uint64_t handle);
  // REQUIRES: handle stored.
  const StoredFrame& Get(uint64_t handle) const;
  // Drops frames without references (after a rejected insert).
  void DropUnreferenced(uint64_t handle);

  size_t size() const { return frames_.size(); }
  // Encoded pixel bytes of all stored frames.
  uint64_t payload_bytes() const { return payload_bytes_; }
  // Payload plus an estimate of per-frame bookkeeping (map nodes, proto).
  uint64_t stored_bytes() const;
  uint64_t next_handle() const { return next_handle_; }
  const std::unordered_map<uint64_t, StoredFrame>& frames() const {
    return frames_;
  }

 private:
  struct IdKey {
    StreamKey stream;
    uint64_t frame_id;
    bool operator==(const IdKey& o) const {
      return stream == o.stream && frame_id == o.frame_id;
    }
  };
  struct IdKeyHash {
    size_t operator()(const IdKey& k) const;
  };
  void Erase(uint64_t handle);

  std::unordered_map<uint64_t, StoredFrame> frames_;
  std::unordered_map<IdKey, uint64_t, IdKeyHash> by_id_;
  uint64_t next_handle_ = 1;
  uint64_t payload_bytes_ = 0;
};

}  // namespace xgdrl::replay

#endif  // XGDRL_REPLAY_FRAME_STORE_H_
