// A write-ahead log of the chunks the replay stored (issue "Reliability"):
// every STORED TransitionChunk is appended, as received, before its ack is
// sent, so a kill -9 of the replay loses no acknowledged transition. The
// log is truncated after each table checkpoint; a restart restores the
// checkpoint and then re-inserts the log's chunks. Re-inserting is
// idempotent: the table's per-stream sequence numbers turn chunks the
// checkpoint already holds into DUPLICATEs.
//
// File: "XGRPWAL1", then records [u32 payload bytes][u32 crc32(payload)]
// [payload = serialized proto::TransitionChunk], little-endian. A torn last
// record (the process died mid-write) ends the log; it is cut off on open.
//
// Appends go to the kernel at once (write(2)), which survives a kill -9;
// Sync() adds fdatasync for a machine crash. Not thread-safe.
#ifndef XGDRL_REPLAY_CHUNK_LOG_H_
#define XGDRL_REPLAY_CHUNK_LOG_H_

#include <cstdint>
#include <functional>
#include <memory>
#include <string>

#include "common/status.h"
#include "proto/wire.pb.h"

namespace xgdrl::replay {

class ChunkLog {
 public:
  struct Recovered {
    uint64_t chunks = 0;      // whole records read
    uint64_t torn_bytes = 0;  // bytes after the last whole record, dropped
  };

  // Reads every whole record of `path` (missing file: none) into `on_chunk`
  // (which may reject a chunk: the error stops the reading), cuts a torn
  // tail off, and opens the file for appending.
  static StatusOr<std::unique_ptr<ChunkLog>> Open(
      const std::string& path,
      const std::function<Status(const proto::TransitionChunk&)>& on_chunk,
      Recovered* recovered);
  ~ChunkLog();
  ChunkLog(const ChunkLog&) = delete;
  ChunkLog& operator=(const ChunkLog&) = delete;

  Status Append(const proto::TransitionChunk& chunk);
  Status Sync();
  // Empties the log (after a checkpoint that holds everything in it).
  Status Truncate();

  uint64_t bytes() const { return bytes_; }
  const std::string& path() const { return path_; }

 private:
  ChunkLog(std::string path, int fd, uint64_t bytes)
      : path_(std::move(path)), fd_(fd), bytes_(bytes) {}

  std::string path_;
  int fd_;
  uint64_t bytes_;
};

}  // namespace xgdrl::replay

#endif  // XGDRL_REPLAY_CHUNK_LOG_H_
