// The real xgdrl-eval process on a checkpoint that records its run's
// configuration: no --config needed, from any working directory; --set
// still applies; a checkpoint without a recorded config is refused with
// a pointer to --config; a Q ensemble written by the real
// xgdrl-ensemble-checkpoints evaluates as one.
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <memory>
#include <string>

#include "gtest/gtest.h"
#include "tests/eval/test_checkpoint.h"
#include "tests/util/child_process.h"
#include "transport/config_loader.h"

namespace xgdrl::eval {
namespace {

using std::chrono::milliseconds;
using xgdrl::testing::ChildProcess;

std::string WriteCheckpoint(const std::string& name, bool record_config) {
  StatusOr<proto::RunConfig> config =
      transport::LoadRunConfigFile("orchestration/configs/paper.textproto");
  EXPECT_TRUE(config.ok()) << config.status();
  return testing::WriteCheckpoint(*config, name, record_config);
}

// Runs xgdrl-eval with `args` from the root directory (no repo-relative
// paths resolve there); returns its exit code and the stdout line with
// `needle` (empty if none).
std::pair<int, std::string> RunEval(const std::string& args,
                                    const std::string& needle) {
  ChildProcess p(
      {"/bin/sh", "-c",
       std::string("cd / && exec ") + XGDRL_EVAL_BIN + " " + args + " 2>&1"});
  std::optional<std::string> line = p.ReadLineWith(needle, milliseconds(60000));
  const int code = p.Wait(60);
  EXPECT_NE(code, -1) << "xgdrl-eval did not exit";
  return {code, line.value_or("")};
}

TEST(EvalBinaryTest, UsesTheConfigRecordedInTheCheckpoint) {
  const std::string ckpt = WriteCheckpoint("binary_with_config.ckpt", true);
  const std::string out =
      ::testing::TempDir() + "/binary_eval_out_" + std::to_string(getpid());
  std::filesystem::remove_all(out);
  auto [code, line] = RunEval(
      "--checkpoint " + ckpt + " --episodes 2 --max-frames 30 --out " + out,
      "learner step");
  EXPECT_EQ(code, 0);
  EXPECT_NE(line.find("learner step 7"), std::string::npos) << line;
  EXPECT_NE(line.find("2 episodes"), std::string::npos) << line;
  EXPECT_TRUE(std::ifstream(out + "/eval_episodes.csv").good());
  std::filesystem::remove_all(out);

  // --set applies on top of the recorded config: a checkpoint with a P
  // network cannot be read as one without.
  auto [bad, message] = RunEval(
      "--checkpoint " + ckpt + " --episodes 1 --set learner.train_p=false",
      "train_p");
  EXPECT_NE(bad, 0);
  EXPECT_NE(message.find("learner.train_p=true"), std::string::npos) << message;
}

TEST(EvalBinaryTest, AsksForConfigWhenTheCheckpointRecordsNone) {
  const std::string ckpt = WriteCheckpoint("binary_no_config.ckpt", false);
  auto [code, line] = RunEval("--checkpoint " + ckpt, "--config");
  EXPECT_EQ(code, 2);  // usage: pass --config
  EXPECT_NE(line.find("records no run configuration"), std::string::npos)
      << line;
  // A missing checkpoint is an error, not a usage problem.
  auto [missing, why] =
      RunEval("--checkpoint /nonexistent/learner.ckpt", "cannot open");
  EXPECT_EQ(missing, 1);
  EXPECT_NE(why.find("/nonexistent/learner.ckpt"), std::string::npos) << why;
}

TEST(EvalBinaryTest, EvaluatesAQEnsembleOfCheckpoints) {
  const std::string a = WriteCheckpoint("binary_ens_a.ckpt", true);
  const std::string b = WriteCheckpoint("binary_ens_b.ckpt", true);
  const std::string ens = ::testing::TempDir() + "/binary_ens.ckpt";
  ChildProcess tool({XGDRL_ENSEMBLE_BIN, "--out", ens, a, b});
  ASSERT_EQ(tool.Wait(60), 0);
  const std::string out =
      ::testing::TempDir() + "/binary_ens_out_" + std::to_string(getpid());
  std::filesystem::remove_all(out);
  auto [code, line] = RunEval(
      "--checkpoint " + ens + " --episodes 1 --max-frames 20 --out " + out,
      "learner step");
  EXPECT_EQ(code, 0);
  EXPECT_NE(line.find("a Q ensemble of 2"), std::string::npos) << line;
  std::ifstream summary(out + "/eval_summary.json");
  const std::string json((std::istreambuf_iterator<char>(summary)),
                         std::istreambuf_iterator<char>());
  EXPECT_NE(json.find("\"q_networks\": 2"), std::string::npos) << json;
  std::filesystem::remove_all(out);
  // No checkpoint given is a usage error.
  ChildProcess none({XGDRL_ENSEMBLE_BIN, "--out", ens});
  EXPECT_EQ(none.Wait(60), 2);
}

}  // namespace
}  // namespace xgdrl::eval
