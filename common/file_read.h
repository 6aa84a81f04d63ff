// Reading a small file named by a peer or an operator without trusting it:
// the path must be a regular file (a named pipe, device or directory is
// refused before anything blocks on it) and at most `max_bytes` long.
#ifndef XGDRL_COMMON_FILE_READ_H_
#define XGDRL_COMMON_FILE_READ_H_

#include <cstddef>
#include <string>

#include "common/status.h"

namespace xgdrl {

// The whole file. Errors: NOT_FOUND (no such path), INVALID_ARGUMENT (not a
// regular file), OUT_OF_RANGE (larger than max_bytes), INTERNAL (read error).
// Never blocks on a FIFO: the file is opened non-blocking and checked with
// fstat before the first read.
StatusOr<std::string> ReadSmallRegularFile(const std::string& path,
                                           size_t max_bytes);

}  // namespace xgdrl

#endif  // XGDRL_COMMON_FILE_READ_H_
