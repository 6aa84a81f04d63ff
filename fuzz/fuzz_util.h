// Helpers shared by the libFuzzer targets in fuzz/ (one decoder of peer or
// file input each). Every target defines LLVMFuzzerTestOneInput and must
// return 0 for any input: a decoder answers bad bytes with a Status, never
// with a crash, a hang or unbounded memory.
#ifndef XGDRL_FUZZ_FUZZ_UTIL_H_
#define XGDRL_FUZZ_FUZZ_UTIL_H_

#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>

namespace xgdrl::fuzz {

// A per-process scratch file holding the input, for the decoders that read
// files (weights, checkpoints): rewritten on every call.
inline const std::string& WriteScratchFile(const uint8_t* data, size_t size) {
  static const std::string path = [] {
    const char* dir = std::getenv("TMPDIR");
    return std::string(dir != nullptr && *dir != '\0' ? dir : "/tmp") +
           "/xgdrl_fuzz_input_" + std::to_string(::getpid());
  }();
  std::FILE* f = std::fopen(path.c_str(), "wb");
  if (f == nullptr) std::abort();  // the harness, not the target, failed
  if (size > 0 && std::fwrite(data, 1, size, f) != size) std::abort();
  std::fclose(f);
  return path;
}

}  // namespace xgdrl::fuzz

#endif  // XGDRL_FUZZ_FUZZ_UTIL_H_
