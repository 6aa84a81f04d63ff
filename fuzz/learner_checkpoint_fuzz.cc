// A learner checkpoint (nn/io/learner_checkpoint_file.h), as xgdrl-eval,
// the explainer's --checkpoint and a resuming learner read it.
#include "fuzz/fuzz_util.h"
#include "nn/io/learner_checkpoint_file.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string& path = xgdrl::fuzz::WriteScratchFile(data, size);
  (void)xgdrl::nn::ReadLearnerCheckpointHeader(path);
  (void)xgdrl::nn::ReadLearnerCheckpointFile(path);
  return 0;
}
