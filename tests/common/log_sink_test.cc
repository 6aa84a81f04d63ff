#include "common/log_sink.h"

#include <gtest/gtest.h>

#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

namespace xgdrl {
namespace {

// Lines of threads writing at once arrive whole, each exactly once, with
// the prefix: the stream is only ever written under the sink's mutex.
TEST(LogSinkTest, LinesFromManyThreadsNeverInterleave) {
  std::ostringstream out;
  LogSink sink(&out, "role: ");
  constexpr int kThreads = 4, kLines = 500;
  std::vector<std::thread> threads;
  for (int t = 0; t < kThreads; ++t) {
    threads.emplace_back([&sink, t] {
      for (int i = 0; i < kLines; ++i) {
        sink.Line() << "thread " << t << " line " << i << " "
                    << std::string(40, char('a' + t));
      }
    });
  }
  for (std::thread& t : threads) t.join();

  std::istringstream in(out.str());
  std::set<std::string> seen;
  std::string line;
  int count = 0;
  while (std::getline(in, line)) {
    ++count;
    seen.insert(line);
  }
  EXPECT_EQ(count, kThreads * kLines);
  for (int t = 0; t < kThreads; ++t) {
    for (int i = 0; i < kLines; ++i) {
      const std::string expected = "role: thread " + std::to_string(t) +
                                   " line " + std::to_string(i) + " " +
                                   std::string(40, char('a' + t));
      ASSERT_EQ(seen.count(expected), 1u) << expected;
    }
  }
}

}  // namespace
}  // namespace xgdrl
