// Replays a fuzz target's committed corpus (XGDRL_FUZZ_CORPUS, a directory)
// as an ordinary test under the normal compiler: every seed and every input
// the fuzzers found must still run through LLVMFuzzerTestOneInput cleanly
// (a crash or a sanitizer report fails the test).
#include <gtest/gtest.h>

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size);

namespace {

TEST(FuzzCorpusTest, EveryCommittedInputRunsCleanly) {
  namespace fs = std::filesystem;
  const fs::path dir = XGDRL_FUZZ_CORPUS;
  ASSERT_TRUE(fs::is_directory(dir)) << dir;
  int inputs = 0;
  for (const auto& entry : fs::recursive_directory_iterator(dir)) {
    if (!entry.is_regular_file()) continue;
    std::ifstream in(entry.path(), std::ios::binary);
    const std::vector<uint8_t> bytes((std::istreambuf_iterator<char>(in)),
                                     std::istreambuf_iterator<char>());
    EXPECT_EQ(LLVMFuzzerTestOneInput(bytes.data(), bytes.size()), 0)
        << entry.path();
    ++inputs;
  }
  EXPECT_GT(inputs, 0) << "empty corpus " << dir;
}

}  // namespace
