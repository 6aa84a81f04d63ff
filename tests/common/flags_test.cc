#include "common/flags.h"

#include <gtest/gtest.h>

namespace xgdrl {
namespace {

struct Parsed {
  int64_t seed = 7;
  double rate = 0.5;
  std::string name = "x";
  bool quiet = false;
  std::vector<std::string> files;
};

Status ParseInto(const std::vector<std::string>& args, Parsed* p,
                 FlagSet* flags) {
  flags->AddInt("seed", &p->seed, "seed");
  flags->AddDouble("rate", &p->rate, "rate");
  flags->AddString("name", &p->name, "name");
  flags->AddBool("quiet", &p->quiet, "quiet");
  flags->AddList("files", &p->files, "files");
  return flags->Parse(args);
}

TEST(FlagsTest, ParsesEveryKindAndKeepsDefaults) {
  Parsed p;
  FlagSet flags("t", "test");
  ASSERT_TRUE(ParseInto({"--seed", "42", "--rate=0.25", "--quiet", "--files",
                         "a", "b", "c", "pos"},
                        &p, &flags)
                  .ok());
  EXPECT_EQ(p.seed, 42);
  EXPECT_DOUBLE_EQ(p.rate, 0.25);
  EXPECT_EQ(p.name, "x");
  EXPECT_TRUE(p.quiet);
  // A list takes everything up to the next flag, so "pos" is in it.
  EXPECT_EQ(p.files, (std::vector<std::string>{"a", "b", "c", "pos"}));
  EXPECT_TRUE(flags.WasSet("seed"));
  EXPECT_FALSE(flags.WasSet("name"));
}

TEST(FlagsTest, RejectsUnknownFlagsAndBadNumbers) {
  {
    Parsed p;
    FlagSet flags("t", "test");
    Status s = ParseInto({"--sed", "1"}, &p, &flags);
    EXPECT_EQ(s.code(), StatusCode::kInvalidArgument);
    EXPECT_NE(s.message().find("--sed"), std::string::npos);
  }
  {
    Parsed p;
    FlagSet flags("t", "test");
    EXPECT_FALSE(ParseInto({"--seed", "12x"}, &p, &flags).ok());
  }
  {
    Parsed p;
    FlagSet flags("t", "test");
    EXPECT_FALSE(ParseInto({"--rate"}, &p, &flags).ok());
  }
}

TEST(FlagsTest, HelpStopsParsingAndListsFlags) {
  Parsed p;
  FlagSet flags("prog", "does things");
  ASSERT_TRUE(ParseInto({"--help", "--bogus"}, &p, &flags).ok());
  EXPECT_TRUE(flags.help_requested());
  EXPECT_NE(flags.Usage().find("--seed INT"), std::string::npos);
}

TEST(FlagsTest, ParseDoubleList) {
  auto v = ParseDoubleList("-1,0.5,0");
  ASSERT_TRUE(v.ok());
  EXPECT_EQ(*v, (std::vector<double>{-1, 0.5, 0}));
  EXPECT_FALSE(ParseDoubleList("1,,2").ok());
  EXPECT_FALSE(ParseDoubleList("a").ok());
}

}  // namespace
}  // namespace xgdrl
