#include "env/tools/env_cli.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>

namespace xgdrl::env {
namespace {

struct CliRun {
  int code;
  std::string out;
  std::string err;
};

CliRun Cli(std::vector<std::string> args) {
  args.insert(args.begin(), "xgdrl-env");
  std::vector<char*> argv;
  for (std::string& a : args) argv.push_back(a.data());
  std::ostringstream out, err;
  const int code =
      EnvCliMain(static_cast<int>(argv.size()), argv.data(), out, err);
  return {code, out.str(), err.str()};
}

std::string Temp(const std::string& name) {
  return ::testing::TempDir() + "/xgdrl_env_cli_" + name;
}

int CountLines(const std::string& path) {
  std::ifstream in(path);
  int n = 0;
  for (std::string line; std::getline(in, line);) ++n;
  return n;
}

TEST(EnvCliTest, HelpAndUsageErrors) {
  EXPECT_EQ(Cli({"--help"}).code, 0);
  CliRun help = Cli({"rollout", "--help"});
  EXPECT_EQ(help.code, 0);
  EXPECT_NE(help.out.find("--max-steps"), std::string::npos);
  EXPECT_EQ(Cli({"bench", "--help"}).code, 0);
  EXPECT_EQ(Cli({}).code, 2);
  EXPECT_EQ(Cli({"fly"}).code, 2);
  CliRun unknown = Cli({"rollout", "--policy", "random", "--speed", "3"});
  EXPECT_EQ(unknown.code, 2);
  EXPECT_NE(unknown.err.find("--speed"), std::string::npos);
  EXPECT_EQ(Cli({"rollout"}).code, 2);  // neither --action nor --policy
  EXPECT_EQ(Cli({"rollout", "--action", "0,2,0"}).code, 2);
  EXPECT_EQ(Cli({"rollout", "--policy", "greedy"}).code, 2);
  EXPECT_EQ(Cli({"bench", "--seconds", "0"}).code, 2);
  CliRun missing =
      Cli({"rollout", "--policy", "random", "--track", Temp("nope.json")});
  EXPECT_EQ(missing.code, 1);
  EXPECT_NE(missing.err.find("nope.json"), std::string::npos);
}

TEST(EnvCliTest, RolloutWritesOneCsvRowPerStep) {
  const std::string csv = Temp("steps.csv");
  CliRun r = Cli({"rollout", "--seed", "2", "--episodes", "2", "--max-steps",
                  "40", "--policy", "random", "--no-render", "--csv", csv});
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("episode 0 seed 2: return"), std::string::npos);
  EXPECT_NE(r.out.find("episode 1 seed 3: return"), std::string::npos);
  EXPECT_EQ(CountLines(csv), 1 + 2 * 40);
  std::ifstream in(csv);
  std::string header;
  std::getline(in, header);
  EXPECT_EQ(header,
            "episode,step,x,y,angle,speed,reward,return,tiles_visited,"
            "tiles_total,terminated,truncated,lap_finished");
}

TEST(EnvCliTest, SavedTrackReplaysTheSameEpisode) {
  const std::string track = Temp("track.json");
  CliRun a = Cli({"rollout", "--seed", "9", "--max-steps", "120", "--action",
                  "0.1,0.5,0", "--no-render", "--save-track", track});
  ASSERT_EQ(a.code, 0) << a.err;
  CliRun b = Cli({"rollout", "--track", track, "--max-steps", "120", "--action",
                  "0.1,0.5,0", "--no-render"});
  ASSERT_EQ(b.code, 0) << b.err;
  EXPECT_EQ(a.out, b.out);  // same seed recorded, same return
}

TEST(EnvCliTest, FramesAreWrittenPerStep) {
  const std::string dir = Temp("frames");
  std::filesystem::remove_all(dir);
  CliRun r = Cli(
      {"rollout", "--max-steps", "3", "--action", "0,1,0", "--frames", dir});
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_TRUE(std::filesystem::exists(dir + "/ep000_step0000.png"));
  EXPECT_TRUE(std::filesystem::exists(dir + "/ep000_step0003.png"));
  EXPECT_EQ(Cli({"rollout", "--max-steps", "3", "--action", "0,1,0", "--frames",
                 dir, "--no-render"})
                .code,
            2);
}

}  // namespace
}  // namespace xgdrl::env
