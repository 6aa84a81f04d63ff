// "It learns": a short smoke-preset training run's mean return (last 20
// episodes) rises well above a uniformly random policy's, both measured
// here with the same cluster script and preset (150-frame episodes, paper
// reward shaping). Label `slow` (about 2 minutes on a loaded 2-core box).
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <numeric>
#include <sstream>

#include "tests/integration/process.h"

namespace xgdrl {
namespace {

using Process = testing::ChildProcess;
using testing::ReadFile;

// The return column (4th) of the learner's episodes.csv, in arrival order.
std::vector<double> Returns(const std::string& run_dir) {
  std::istringstream in(ReadFile(run_dir + "/episodes.csv"));
  std::string line;
  std::vector<double> out;
  std::getline(in, line);  // header
  while (std::getline(in, line)) {
    std::istringstream row(line);
    std::string cell;
    for (int i = 0; i < 4 && std::getline(row, cell, ','); ++i) {
    }
    out.push_back(std::stod(cell));
  }
  return out;
}

std::vector<double> RunCluster(const std::string& dir, const std::string& name,
                               int seconds, std::vector<std::string> sets) {
  const std::string run_dir = dir + "/" + name;
  std::vector<std::string> args = testing::ClusterScriptArgs(
      run_dir, seconds, {"--set", "learner.max_updates=0"});
  args.insert(args.end(), sets.begin(), sets.end());
  Process script(args, dir + "/" + name + ".log");
  EXPECT_EQ(script.Wait(seconds + 120), 0) << script.Log();
  return Returns(run_dir);
}

TEST(LearningTest, MeanReturnRisesWellAboveRandom) {
  const std::string dir =
      ::testing::TempDir() + "/xgdrl_learning_" + std::to_string(getpid());
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  setenv("XGDRL_BUILD_DIR",
         std::filesystem::path(XGDRL_ACTOR_BIN)
             .parent_path()
             .parent_path()
             .c_str(),
         1);
  // Random: epsilon stays 1.
  const std::vector<double> random = RunCluster(
      dir, "random", 20, {"actor.epsilon.min=1", "actor.epsilon.decay=1"});
  ASSERT_GE(random.size(), 20u);
  const double n = random.size();
  const double mean = std::accumulate(random.begin(), random.end(), 0.0) / n;
  double var = 0;
  for (double r : random) var += (r - mean) * (r - mean);
  const double sd = std::sqrt(var / (n - 1));

  const std::vector<double> trained = RunCluster(dir, "trained", 90, {});
  ASSERT_GE(trained.size(), 40u);
  const double last20 =
      std::accumulate(trained.end() - 20, trained.end(), 0.0) / 20;
  // Well above: 10 points and 4 standard errors of a 20-episode mean.
  EXPECT_GT(last20, mean + std::max(10.0, 4 * sd / std::sqrt(20.0)))
      << "random mean " << mean << " (sd " << sd << ", " << random.size()
      << " episodes), trained last-20 mean " << last20 << " (" << trained.size()
      << " episodes)";
  std::cout << "random mean return " << mean << " (sd " << sd << ", n "
            << random.size() << "); trained mean of the last 20 episodes "
            << last20 << " after " << trained.size() << " episodes"
            << std::endl;
}

}  // namespace
}  // namespace xgdrl
