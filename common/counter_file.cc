#include "common/counter_file.h"

#include <fcntl.h>
#include <sys/mman.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

#include "common/check.h"
#include "common/file_read.h"

namespace xgdrl {
namespace {

constexpr char kMagic[8] = {'X', 'G', 'C', 'N', 'T', '0', '0', '1'};
constexpr int kHeaderWords = 2;  // magic, count

size_t FileBytes(int count) {
  return sizeof(uint64_t) * static_cast<size_t>(kHeaderWords + count);
}

Status Errno(const std::string& what, const std::string& path) {
  return UnavailableError(what + " " + path + ": " + std::strerror(errno));
}

}  // namespace

StatusOr<std::unique_ptr<CounterFile>> CounterFile::Create(
    const std::string& path, int count) {
  if (count < 1 || count > kMaxCounters) {
    return InvalidArgumentError("a counter file holds 1.." +
                                std::to_string(kMaxCounters) +
                                " counters, not " + std::to_string(count));
  }
  const int fd =
      ::open(path.c_str(), O_RDWR | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) return Errno("cannot create", path);
  const size_t bytes = FileBytes(count);
  if (::ftruncate(fd, static_cast<off_t>(bytes)) != 0) {
    Status s = Errno("cannot size", path);
    ::close(fd);
    return s;
  }
  void* map = ::mmap(nullptr, bytes, PROT_READ | PROT_WRITE, MAP_SHARED, fd, 0);
  Status mapped = map == MAP_FAILED ? Errno("cannot map", path) : Status::Ok();
  ::close(fd);  // the mapping keeps the file
  XG_RETURN_IF_ERROR(mapped);
  auto* words = static_cast<uint64_t*>(map);
  std::memcpy(&words[0], kMagic, sizeof(kMagic));
  words[1] = static_cast<uint64_t>(count);
  return std::unique_ptr<CounterFile>(new CounterFile(path, words, count));
}

CounterFile::CounterFile(std::string path, uint64_t* words, int count)
    : path_(std::move(path)), words_(words), count_(count) {}

CounterFile::~CounterFile() { ::munmap(words_, FileBytes(count_)); }

void CounterFile::Set(int i, uint64_t value) {
  XG_CHECK(i >= 0 && i < count_) << "counter " << i << " of " << count_;
  __atomic_store_n(&words_[kHeaderWords + i], value, __ATOMIC_RELAXED);
}

uint64_t CounterFile::Get(int i) const {
  XG_CHECK(i >= 0 && i < count_) << "counter " << i << " of " << count_;
  return __atomic_load_n(&words_[kHeaderWords + i], __ATOMIC_RELAXED);
}

StatusOr<std::vector<uint64_t>> ReadCounterFile(const std::string& path) {
  StatusOr<std::string> read =
      ReadSmallRegularFile(path, FileBytes(CounterFile::kMaxCounters));
  if (read.status().code() == StatusCode::kOutOfRange) {
    return DataLossError(path + " is too large for a counter file");
  }
  XG_RETURN_IF_ERROR(read.status());
  const std::string& bytes = *read;
  uint64_t count = 0;
  if (bytes.size() < FileBytes(0) ||
      std::memcmp(bytes.data(), kMagic, sizeof(kMagic)) != 0) {
    return DataLossError(path + " is not a counter file");
  }
  std::memcpy(&count, bytes.data() + sizeof(uint64_t), sizeof(count));
  if (count < 1 || count > CounterFile::kMaxCounters ||
      bytes.size() != FileBytes(static_cast<int>(count))) {
    return DataLossError(path + ": " + std::to_string(bytes.size()) +
                         " bytes do not hold " + std::to_string(count) +
                         " counters");
  }
  std::vector<uint64_t> values(count);
  std::memcpy(values.data(), bytes.data() + FileBytes(0),
              count * sizeof(uint64_t));
  return values;
}

}  // namespace xgdrl
