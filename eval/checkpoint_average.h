// The average of several learner checkpoints of one run: each online
// network's parameters (Q, and the paper's P and the success network when
// every file has them) are the element-wise mean over the files, which
// smooths the policy's swings between checkpoints minutes apart (weight
// averaging, as in stochastic weight averaging). Everything else (Adam
// state, target networks, header counters, the recorded RunConfig) is the
// last file's, so the result evaluates and explains like any checkpoint;
// resuming training from it restarts Adam's moments from the last file's.
// A file's Q ensemble (checkpoint_ensemble.h) is not carried over.
//
// Errors: file errors as nn::ReadLearnerCheckpointFile (NotFound, DataLoss);
// InvalidArgument for no input or files that disagree on an architecture or
// on which networks they hold. Blocking file I/O; thread-safe.
#ifndef XGDRL_EVAL_CHECKPOINT_AVERAGE_H_
#define XGDRL_EVAL_CHECKPOINT_AVERAGE_H_

#include <string>
#include <vector>

#include "common/status.h"
#include "nn/io/learner_checkpoint_file.h"

namespace xgdrl::eval {

StatusOr<nn::LearnerCheckpointFile> AverageCheckpoints(
    const std::vector<std::string>& paths);

// AverageCheckpoints, written to `out` (atomically).
Status WriteAveragedCheckpoint(const std::vector<std::string>& paths,
                               const std::string& out);

}  // namespace xgdrl::eval

#endif  // XGDRL_EVAL_CHECKPOINT_AVERAGE_H_
