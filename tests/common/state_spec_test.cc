#include "common/state_spec.h"

#include <gtest/gtest.h>

namespace xgdrl {
namespace {

TEST(StateSpecTest, DefaultsAreThePapersAndSizesFollow) {
  const StateSpec paper;
  EXPECT_EQ(paper.frame_stack, 3);
  EXPECT_EQ(paper.frame_size, 96);
  EXPECT_EQ(paper.num_actions, 12);
  EXPECT_EQ(paper.frame_pixels(), 96 * 96);
  EXPECT_EQ(paper.input_size(), 3 * 96 * 96);
  EXPECT_EQ(paper.ToString(), "3x96x96, 12 actions");
  EXPECT_TRUE(ValidateStateSpec(paper).ok());

  StateSpec four = paper;
  four.frame_stack = 4;
  EXPECT_NE(four, paper);
  EXPECT_EQ(four.input_size(), 4 * 96 * 96);
}

TEST(StateSpecTest, ValidationNamesTheFieldAndTheBounds) {
  struct Case {
    StateSpec spec;
    const char* message;
  };
  const Case cases[] = {
      {{0, 96, 12}, "env.frame_stack must be in [1, 16], got 0"},
      {{17, 96, 12}, "env.frame_stack must be in [1, 16], got 17"},
      {{4, 7, 12}, "env.frame_size must be in [8, 1024], got 7"},
      {{4, 1025, 12}, "env.frame_size must be in [8, 1024], got 1025"},
      {{4, 96, 0}, "env.num_actions must be in [1, 256], got 0"},
      {{4, 96, 257}, "env.num_actions must be in [1, 256], got 257"},
      {{-1, 96, 12}, "env.frame_stack must be in [1, 16], got -1"},
  };
  for (const Case& c : cases) {
    const Status s = ValidateStateSpec(c.spec, "env.");
    EXPECT_EQ(s.code(), StatusCode::kInvalidArgument) << c.message;
    EXPECT_EQ(s.message(), c.message);
  }
  // The bounds themselves are valid.
  EXPECT_TRUE(ValidateStateSpec({1, 8, 1}).ok());
  EXPECT_TRUE(ValidateStateSpec({16, 1024, 256}).ok());
}

}  // namespace
}  // namespace xgdrl
