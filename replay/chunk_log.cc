#include "replay/chunk_log.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <vector>

#include "common/atomic_file.h"

namespace xgdrl::replay {
namespace {

constexpr char kMagic[8] = {'X', 'G', 'R', 'P', 'W', 'A', 'L', '1'};
constexpr size_t kRecordHeader = 8;
// A chunk is at most the replay's max_message_bytes (64 MiB by default);
// larger lengths can only be corruption.
constexpr uint32_t kMaxRecordBytes = uint32_t{256} << 20;

Status Errno(const std::string& what, const std::string& path) {
  return InternalError(what + " " + path + ": " + std::strerror(errno));
}

void PutU32(char* p, uint32_t v) {
  for (int i = 0; i < 4; ++i) p[i] = static_cast<char>((v >> (8 * i)) & 0xFF);
}
uint32_t GetU32(const char* p) {
  uint32_t v = 0;
  for (int i = 0; i < 4; ++i) {
    v |= uint32_t{static_cast<unsigned char>(p[i])} << (8 * i);
  }
  return v;
}

Status WriteAll(int fd, const char* data, size_t n, const std::string& path) {
  while (n > 0) {
    const ssize_t w = ::write(fd, data, n);
    if (w < 0) {
      if (errno == EINTR) continue;
      return Errno("cannot write", path);
    }
    data += w;
    n -= static_cast<size_t>(w);
  }
  return Status::Ok();
}

// Reads exactly n bytes; false at EOF before n (a torn record).
StatusOr<bool> ReadExactly(int fd, char* data, size_t n,
                           const std::string& path) {
  while (n > 0) {
    const ssize_t r = ::read(fd, data, n);
    if (r < 0) {
      if (errno == EINTR) continue;
      return Errno("cannot read", path);
    }
    if (r == 0) return false;
    data += r;
    n -= static_cast<size_t>(r);
  }
  return true;
}

}  // namespace

StatusOr<std::unique_ptr<ChunkLog>> ChunkLog::Open(
    const std::string& path,
    const std::function<Status(const proto::TransitionChunk&)>& on_chunk,
    Recovered* recovered) {
  *recovered = {};
  const int fd = ::open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  if (fd < 0) return Errno("cannot open", path);
  std::unique_ptr<ChunkLog> log(new ChunkLog(path, fd, 0));
  struct stat st;
  if (::fstat(fd, &st) != 0) return Errno("cannot stat", path);
  if (!S_ISREG(st.st_mode)) {
    return InvalidArgumentError(path + ": not a regular file");
  }
  const uint64_t size = static_cast<uint64_t>(st.st_size);
  uint64_t good = 0;  // bytes up to the last whole record
  if (size >= sizeof(kMagic)) {
    char magic[sizeof(kMagic)];
    XG_ASSIGN_OR_RETURN(bool whole,
                        ReadExactly(fd, magic, sizeof(magic), path));
    if (!whole || std::memcmp(magic, kMagic, sizeof(kMagic)) != 0) {
      return DataLossError(path + " is not a replay chunk log");
    }
    good = sizeof(kMagic);
    std::string payload;
    while (true) {
      char header[kRecordHeader];
      XG_ASSIGN_OR_RETURN(whole, ReadExactly(fd, header, sizeof(header), path));
      if (!whole) break;
      const uint32_t n = GetU32(header);
      if (n > kMaxRecordBytes) break;
      payload.resize(n);
      XG_ASSIGN_OR_RETURN(whole, ReadExactly(fd, payload.data(), n, path));
      if (!whole || Crc32(payload.data(), n) != GetU32(header + 4)) break;
      proto::TransitionChunk chunk;
      if (!chunk.ParseFromString(payload)) break;
      XG_RETURN_IF_ERROR(on_chunk(chunk));
      ++recovered->chunks;
      good += sizeof(header) + n;
    }
  }
  recovered->torn_bytes = size - std::min(size, good);
  if (good == 0) {
    // New or shorter than the magic: start the file afresh.
    if (::ftruncate(fd, 0) != 0) return Errno("cannot truncate", path);
    if (::lseek(fd, 0, SEEK_SET) < 0) return Errno("cannot seek", path);
    XG_RETURN_IF_ERROR(WriteAll(fd, kMagic, sizeof(kMagic), path));
    good = sizeof(kMagic);
  } else if (good < size && ::ftruncate(fd, static_cast<off_t>(good)) != 0) {
    return Errno("cannot cut the torn tail of", path);
  }
  if (::lseek(fd, static_cast<off_t>(good), SEEK_SET) < 0) {
    return Errno("cannot seek", path);
  }
  log->bytes_ = good;
  return log;
}

ChunkLog::~ChunkLog() {
  if (fd_ >= 0) ::close(fd_);
}

Status ChunkLog::Append(const proto::TransitionChunk& chunk) {
  std::string record(kRecordHeader, '\0');
  if (!chunk.AppendToString(&record)) {
    return InternalError("cannot serialize a chunk for " + path_);
  }
  const size_t n = record.size() - kRecordHeader;
  PutU32(record.data(), static_cast<uint32_t>(n));
  PutU32(record.data() + 4, Crc32(record.data() + kRecordHeader, n));
  // One write(2) per record: a kill -9 leaves it whole or torn, never
  // interleaved.
  XG_RETURN_IF_ERROR(WriteAll(fd_, record.data(), record.size(), path_));
  bytes_ += record.size();
  return Status::Ok();
}

Status ChunkLog::Sync() {
  if (::fdatasync(fd_) != 0) return Errno("cannot sync", path_);
  return Status::Ok();
}

Status ChunkLog::Truncate() {
  if (::ftruncate(fd_, static_cast<off_t>(sizeof(kMagic))) != 0) {
    return Errno("cannot truncate", path_);
  }
  if (::lseek(fd_, static_cast<off_t>(sizeof(kMagic)), SEEK_SET) < 0) {
    return Errno("cannot seek", path_);
  }
  bytes_ = sizeof(kMagic);
  return Sync();
}

}  // namespace xgdrl::replay
