#include "common/tool_main.h"

#include <gtest/gtest.h>

namespace xgdrl {
namespace {

TEST(ToolMainTest, MapsStatusToExitCodeAndPrintsTheError) {
  EXPECT_EQ(RunToolMain("t", [] { return Status::Ok(); }), 0);
  testing::internal::CaptureStderr();
  EXPECT_EQ(RunToolMain("t", [] { return InvalidArgumentError("bad flag"); }),
            2);
  EXPECT_EQ(RunToolMain("t", [] { return UnavailableError("no peer"); }), 1);
  EXPECT_EQ(testing::internal::GetCapturedStderr(),
            "t: INVALID_ARGUMENT: bad flag\nt: UNAVAILABLE: no peer\n");
}

}  // namespace
}  // namespace xgdrl
