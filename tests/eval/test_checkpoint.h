// Test helper: a learner checkpoint of the initial (seeded) networks of a
// RunConfig, written to the test temp dir; optionally recording the config.
#ifndef XGDRL_TESTS_EVAL_TEST_CHECKPOINT_H_
#define XGDRL_TESTS_EVAL_TEST_CHECKPOINT_H_

#include <memory>
#include <string>

#include "gtest/gtest.h"
#include "learner/checkpoint.h"
#include "learner/update_core.h"

namespace xgdrl::eval::testing {

// Returns the path (TempDir()/name); learner step 7, weights version 3.
inline std::string WriteCheckpoint(const proto::RunConfig& config,
                                   const std::string& name,
                                   bool record_config = false) {
  StatusOr<learner::CoreConfig> cc = learner::CoreConfigFromRunConfig(config);
  EXPECT_TRUE(cc.ok()) << cc.status();
  StatusOr<std::unique_ptr<learner::UpdateCore>> core =
      learner::UpdateCore::Create(*cc, nullptr);
  EXPECT_TRUE(core.ok()) << core.status();
  const std::string path = ::testing::TempDir() + "/" + name;
  proto::LearnerCheckpointHeader header;
  header.set_learner_step(7);
  header.set_weights_version(3);
  if (record_config) *header.mutable_run_config() = config;
  Status s = learner::SaveLearnerCheckpoint(path, header, core->get());
  EXPECT_TRUE(s.ok()) << s;
  return path;
}

}  // namespace xgdrl::eval::testing

#endif  // XGDRL_TESTS_EVAL_TEST_CHECKPOINT_H_
