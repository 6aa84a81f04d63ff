#include "transport/shutdown.h"

#include <gtest/gtest.h>

#include <csignal>

namespace xgdrl::transport {
namespace {

TEST(ShutdownTest, SigtermSetsTheFlagAndRecordsTheSignal) {
  InstallShutdownHandlers();
  EXPECT_FALSE(ShutdownRequested());
  ASSERT_EQ(std::raise(SIGTERM), 0);  // handled synchronously on this thread
  EXPECT_TRUE(ShutdownRequested());
  EXPECT_EQ(ShutdownSignal(), SIGTERM);
  RequestShutdown();  // a later request keeps the first cause
  EXPECT_EQ(ShutdownSignal(), SIGTERM);
}

}  // namespace
}  // namespace xgdrl::transport
