// The roles' shared prologue: --config and --set load the config, an
// endpoint flag replaces only its own endpoint, an empty or absent one
// leaves the config's, --help parses nothing further.
#include "transport/role_command_line.h"

#include <gtest/gtest.h>

#include <string>
#include <vector>

namespace xgdrl::transport {
namespace {

StatusOr<std::optional<proto::RunConfig>> ParseWith(
    std::vector<std::string> args) {
  FlagSet flags("t", "test");
  RoleCommandLine cli(&flags,
                      {{"replay", EndpointField::kReplay, "replay"},
                       {"stats", EndpointField::kLearnerStats, "stats"}});
  int64_t own = 0;
  flags.AddInt("own", &own, "a role's own flag");
  args.insert(args.begin(), "t");
  std::vector<char*> argv;
  for (std::string& a : args) argv.push_back(a.data());
  StatusOr<std::optional<proto::RunConfig>> r =
      cli.Parse(static_cast<int>(argv.size()), argv.data());
  if (r.ok() && r->has_value()) {
    EXPECT_EQ(own, 3);
  }
  return r;
}

constexpr char kPaper[] = "orchestration/configs/paper.textproto";

TEST(RoleCommandLineTest, EndpointFlagsReplaceOnlyTheirEndpoint) {
  auto r = ParseWith({"--config", kPaper, "--own", "3", "--stats",
                      "tcp://10.0.0.2:7000", "--replay", "", "--set",
                      "learner.batch_size=48"});
  ASSERT_TRUE(r.ok()) << r.status();
  ASSERT_TRUE(r->has_value());
  const proto::RunConfig& c = **r;
  EXPECT_EQ(c.endpoints().learner_stats(), "tcp://10.0.0.2:7000");
  EXPECT_EQ(c.learner().batch_size(), 48u);
  // --replay empty, --weights not a flag here: the preset's endpoints stand.
  StatusOr<proto::RunConfig> preset = LoadRunConfigFile(kPaper);
  ASSERT_TRUE(preset.ok());
  EXPECT_EQ(c.endpoints().replay(), preset->endpoints().replay());
  EXPECT_EQ(c.endpoints().weights(), preset->endpoints().weights());
}

TEST(RoleCommandLineTest, HelpReturnsNoConfigAndErrorsAreUsageErrors) {
  auto help = ParseWith({"--help"});
  ASSERT_TRUE(help.ok()) << help.status();
  EXPECT_FALSE(help->has_value());
  EXPECT_EQ(ParseWith({"--own", "3"}).status().code(),
            StatusCode::kInvalidArgument);  // no --config
  EXPECT_EQ(ParseWith({"--config", kPaper, "--bogus", "1"}).status().code(),
            StatusCode::kInvalidArgument);
  EXPECT_EQ(ParseWith({"--config", "/nonexistent.textproto"}).status().code(),
            StatusCode::kNotFound);
}

}  // namespace
}  // namespace xgdrl::transport
