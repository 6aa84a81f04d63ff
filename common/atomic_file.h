// Files that readers see whole or not at all, for every file the roles
// write (weights, learner and replay checkpoints, calibration maps).
//
//   XG_ASSIGN_OR_RETURN(auto file, AtomicFile::Create(path));
//   XG_RETURN_IF_ERROR(file->Append(bytes.data(), bytes.size()));
//   XG_RETURN_IF_ERROR(file->Commit());
//
// The bytes go to "<path>.tmp.<pid>"; Commit fsyncs them, renames the file
// over `path` and fsyncs the directory, so after a crash at any point the
// path holds the old file or the new one. Writes retry short writes and
// EINTR. A file destroyed before Commit is removed, and `path` is left as
// it was. I/O errors are Unavailable and name the file and errno; calls
// after Commit or after an error are FailedPrecondition. One writer per
// path at a time in a process (the temporary's name is path + pid).
// Thread-compatible (one writer per AtomicFile).
#ifndef XGDRL_COMMON_ATOMIC_FILE_H_
#define XGDRL_COMMON_ATOMIC_FILE_H_

#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>

#include "common/status.h"

namespace xgdrl {

class AtomicFile {
 public:
  static StatusOr<std::unique_ptr<AtomicFile>> Create(const std::string& path);
  ~AtomicFile();
  AtomicFile(const AtomicFile&) = delete;
  AtomicFile& operator=(const AtomicFile&) = delete;

  // Appends `size` bytes and folds them into crc().
  Status Append(const void* data, size_t size);
  // CRC-32 (IEEE, as Crc32) of everything appended so far.
  uint32_t crc() const { return crc_; }
  uint64_t size() const { return size_; }
  // fsync, close, rename over the path, fsync the directory. Once.
  Status Commit();

 private:
  AtomicFile(std::string path, std::string tmp, int fd);
  Status Fail(const std::string& what, const std::string& file);

  const std::string path_;
  const std::string tmp_;
  int fd_;
  uint32_t crc_ = 0;
  uint64_t size_ = 0;
};

// AtomicFile::Create + Append + Commit.
Status WriteFileAtomically(const std::string& path, const std::string& bytes);

// CRC-32 (IEEE 802.3, zlib's) of `size` bytes, continuing from `crc` (0 to
// start): Crc32("123456789") is 0xCBF43926.
uint32_t Crc32(const void* data, size_t size, uint32_t crc = 0);
inline uint32_t Crc32(const std::string& bytes) {
  return Crc32(bytes.data(), bytes.size());
}

}  // namespace xgdrl

#endif  // XGDRL_COMMON_ATOMIC_FILE_H_
