#include "common/file_read.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>

namespace xgdrl {
namespace {

class Fd {
 public:
  explicit Fd(int fd) : fd_(fd) {}
  ~Fd() {
    if (fd_ >= 0) ::close(fd_);
  }
  Fd(const Fd&) = delete;
  Fd& operator=(const Fd&) = delete;
  int get() const { return fd_; }

 private:
  int fd_;
};

}  // namespace

StatusOr<std::string> ReadSmallRegularFile(const std::string& path,
                                           size_t max_bytes) {
  // O_NONBLOCK: opening a FIFO for reading would otherwise wait for a writer.
  Fd fd(::open(path.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC | O_NOCTTY));
  if (fd.get() < 0) {
    const int e = errno;
    if (e == ENOENT || e == ENOTDIR)
      return NotFoundError(path + ": no such file");
    return InvalidArgumentError(path + ": cannot open: " + std::strerror(e));
  }
  struct stat st;
  if (::fstat(fd.get(), &st) != 0) {
    return InternalError(path + ": fstat: " + std::strerror(errno));
  }
  if (!S_ISREG(st.st_mode)) {
    return InvalidArgumentError(path + ": not a regular file");
  }
  if (static_cast<uint64_t>(st.st_size) > max_bytes) {
    return OutOfRangeError(path + ": " + std::to_string(st.st_size) +
                           " bytes, more than the limit of " +
                           std::to_string(max_bytes));
  }
  // Sized by fstat, plus one byte so that a file that grew is noticed; it
  // then grows geometrically, never past max_bytes + 1 (a buffer of
  // max_bytes up front would cost a zero-filled gigabyte for a small file).
  std::string data;
  data.resize(static_cast<size_t>(st.st_size) + 1);
  size_t got = 0;
  while (true) {
    if (got == data.size()) {
      if (data.size() > max_bytes) break;
      data.resize(std::min(data.size() * 2, max_bytes + 1));
    }
    const ssize_t n = ::read(fd.get(), data.data() + got, data.size() - got);
    if (n < 0) {
      if (errno == EINTR) continue;
      return InternalError(path + ": read: " + std::strerror(errno));
    }
    if (n == 0) break;
    got += static_cast<size_t>(n);
  }
  if (got > max_bytes) {
    return OutOfRangeError(path + ": larger than the limit of " +
                           std::to_string(max_bytes) + " bytes");
  }
  data.resize(got);
  return data;
}

}  // namespace xgdrl
