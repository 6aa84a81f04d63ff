#include "common/status.h"

#include <gtest/gtest.h>

namespace xgdrl {
namespace {

StatusOr<int> Half(int x) {
  if (x % 2 != 0) return InvalidArgumentError("odd: " + std::to_string(x));
  return x / 2;
}

StatusOr<int> Quarter(int x) {
  XG_ASSIGN_OR_RETURN(int h, Half(x));
  XG_ASSIGN_OR_RETURN(int q, Half(h));
  return q;
}

TEST(StatusTest, OkAndErrorsFormat) {
  EXPECT_TRUE(Status::Ok().ok());
  EXPECT_EQ(Status::Ok().ToString(), "OK");
  Status s = DataLossError("file truncated");
  EXPECT_FALSE(s.ok());
  EXPECT_EQ(s.code(), StatusCode::kDataLoss);
  EXPECT_EQ(s.ToString(), "DATA_LOSS: file truncated");
  EXPECT_EQ(s.WithContext("track.json").message(),
            "track.json: file truncated");
}

TEST(StatusTest, AssignOrReturnPropagatesTheFirstError) {
  ASSERT_TRUE(Quarter(8).ok());
  EXPECT_EQ(*Quarter(8), 2);
  StatusOr<int> r = Quarter(6);  // 6 -> 3 -> odd
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.status().message(), "odd: 3");
}

TEST(StatusDeathTest, ValueOfErrorAborts) {
  StatusOr<int> r = Half(3);
  EXPECT_DEATH((void)r.value(), "odd: 3");
}

}  // namespace
}  // namespace xgdrl
