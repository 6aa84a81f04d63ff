// Counters that outlive their process: a small file of 64-bit values mapped
// into memory (MAP_SHARED). A Set is a plain store into the page cache, with
// no system call, so a writer can publish on every step, and the values are
// in the file even if the writer is killed with SIGKILL the next instant (a
// machine crash can lose them: nothing is fsynced).
//
//   XG_ASSIGN_OR_RETURN(auto counters, CounterFile::Create(path, 4));
//   counters->Set(0, steps);
//   ...
//   XG_ASSIGN_OR_RETURN(std::vector<uint64_t> v, ReadCounterFile(path));
//
// Layout, little-endian: the magic "XGCNT001", the count N, then N values.
// Another process may read the file while the writer runs; each value is
// stored and read whole (aligned 8-byte atomics), but a reader may see one
// value newer than another.
// Thread safety: Set/Get from any thread; each value is atomic on its own.
#ifndef XGDRL_COMMON_COUNTER_FILE_H_
#define XGDRL_COMMON_COUNTER_FILE_H_

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "common/status.h"

namespace xgdrl {

class CounterFile {
 public:
  static constexpr int kMaxCounters = 512;

  // Creates (or truncates) `path` with `count` zero values and maps it.
  // InvalidArgument for a count outside [1, kMaxCounters]; Unavailable
  // (naming the file and errno) when it cannot be created or mapped.
  static StatusOr<std::unique_ptr<CounterFile>> Create(const std::string& path,
                                                       int count);
  ~CounterFile();
  CounterFile(const CounterFile&) = delete;
  CounterFile& operator=(const CounterFile&) = delete;

  int count() const { return count_; }
  const std::string& path() const { return path_; }
  // REQUIRES: 0 <= i < count().
  void Set(int i, uint64_t value);
  uint64_t Get(int i) const;

 private:
  CounterFile(std::string path, uint64_t* words, int count);

  const std::string path_;
  uint64_t* const words_;  // the mapping: magic, count, values
  const int count_;
};

// The values of a counter file. NotFound if it does not exist; DataLoss if
// its magic, count or size is wrong.
StatusOr<std::vector<uint64_t>> ReadCounterFile(const std::string& path);

}  // namespace xgdrl

#endif  // XGDRL_COMMON_COUNTER_FILE_H_
