// Test helper for live-socket fuzzing: random and mutated frames made from
// a fuzz corpus directory (fuzz/corpus/<target>/), deterministic given the
// seed.
#ifndef XGDRL_TESTS_INTEGRATION_FRAME_MUTATOR_H_
#define XGDRL_TESTS_INTEGRATION_FRAME_MUTATOR_H_

#include <algorithm>
#include <cstdint>
#include <filesystem>
#include <random>
#include <string>
#include <vector>

#include "tests/integration/process.h"

namespace xgdrl::testing {

class FrameMutator {
 public:
  FrameMutator(const std::string& corpus_dir, uint64_t seed) : rng_(seed) {
    for (const auto& entry : std::filesystem::directory_iterator(corpus_dir)) {
      seeds_.push_back(ReadFile(entry.path().string()));
    }
  }
  bool empty() const { return seeds_.empty(); }

  // One frame: random bytes, bit flips, a truncation, an insertion or a
  // splice of two corpus inputs. REQUIRES: !empty().
  std::string Next() {
    std::string m = seeds_[Pick(seeds_.size())];
    switch (rng_() % 5) {
      case 0:
        m.assign(Pick(300), '\0');
        for (char& ch : m) ch = static_cast<char>(rng_());
        break;
      case 1:
        for (size_t k = 0, n = 1 + Pick(8); k < n && !m.empty(); ++k) {
          m[Pick(m.size())] ^= static_cast<char>(1 << Pick(8));
        }
        break;
      case 2:
        m.resize(Pick(m.size() + 1));
        break;
      case 3:
        m.insert(Pick(m.size() + 1), std::string(1 + Pick(16), '\x80'));
        break;
      default:
        m = m.substr(0, Pick(m.size() + 1)) + seeds_[Pick(seeds_.size())];
    }
    return m;
  }

 private:
  size_t Pick(size_t n) {
    return static_cast<size_t>(rng_() % std::max<size_t>(n, 1));
  }

  std::mt19937_64 rng_;
  std::vector<std::string> seeds_;
};

}  // namespace xgdrl::testing

#endif  // XGDRL_TESTS_INTEGRATION_FRAME_MUTATOR_H_
