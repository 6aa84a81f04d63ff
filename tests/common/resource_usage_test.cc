#include "common/resource_usage.h"

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <thread>
#include <vector>

namespace xgdrl {
namespace {

TEST(ResourceUsageTest, ReadsPlausibleFiguresOfThisProcess) {
  StatusOr<ResourceUsage> u = ReadResourceUsage();
  ASSERT_TRUE(u.ok()) << u.status();
  EXPECT_GT(u->pid, 0);
  EXPECT_GT(u->rss_bytes, 1 << 20);  // a gtest binary holds more than 1 MiB
  EXPECT_GE(u->vms_bytes, u->rss_bytes);
  EXPECT_GE(u->peak_rss_bytes, u->rss_bytes);
  EXPECT_GE(u->threads, 1);
}

TEST(ResourceUsageTest, ResidentMemoryGrowsWhenPagesAreTouched) {
  int64_t before = ReadResourceUsage()->rss_bytes;
  std::vector<char> block(64 << 20, 1);  // 64 MiB, every page written
  int64_t after = ReadResourceUsage()->rss_bytes;
  EXPECT_GT(after - before, 48 << 20) << "block[0]=" << int(block[0]);
}

TEST(ResourceUsageTest, CountsThreadsAndBusyCpu) {
  ResourceSampler sampler;
  int64_t threads_before = ReadResourceUsage()->threads;
  std::atomic<bool> stop{false};
  std::thread spinner([&] {
    while (!stop.load(std::memory_order_relaxed)) {
    }
  });
  EXPECT_EQ(ReadResourceUsage()->threads, threads_before + 1);
  // Burn CPU on this thread until the process has used 0.2 s more CPU time,
  // so the sample below sees real work whatever the machine's load.
  double start = ReadResourceUsage()->cpu_seconds_total;
  while (ReadResourceUsage()->cpu_seconds_total < start + 0.2) {
  }
  stop = true;
  spinner.join();
  StatusOr<ResourceUsage> u = sampler.Sample();
  ASSERT_TRUE(u.ok());
  EXPECT_GT(u->cpu_percent, 10.0);
  EXPECT_GE(u->cpu_seconds_total, start + 0.2);
}

TEST(ResourceUsageTest, UnknownPidIsNotFound) {
  StatusOr<ResourceUsage> u = ReadResourceUsage(999999999);
  ASSERT_FALSE(u.ok());
  EXPECT_EQ(u.status().code(), StatusCode::kNotFound);
}

}  // namespace
}  // namespace xgdrl
