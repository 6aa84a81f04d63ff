// Learner checkpoints: everything --resume needs to continue bit-for-bit:
// Q and P parameters with their Adam state (m, v, step), both target
// networks, and the counters (proto LearnerCheckpointHeader in
// proto/wire.proto).
//
// The file format is nn/io/learner_checkpoint_file.h (which readers that
// need no trainer use directly).
//
// Load checks magic, size, CRC, format, architecture and tensor shapes
// (DataLoss / InvalidArgument / FailedPrecondition); on an error the core
// may be partly loaded and must not be used. Blocking file I/O.
#ifndef XGDRL_LEARNER_CHECKPOINT_H_
#define XGDRL_LEARNER_CHECKPOINT_H_

#include <string>
#include <vector>

#include "common/status.h"
#include "learner/update_core.h"
#include "nn/io/learner_checkpoint_file.h"
#include "proto/wire.pb.h"

namespace xgdrl::learner {

// header.format_version, has_p and q_ensemble_members are filled in here.
// q_ensemble: further Q-networks stored with the file
// (nn::LearnerCheckpointFile::q_ensemble).
Status SaveLearnerCheckpoint(const std::string& path,
                             proto::LearnerCheckpointHeader header,
                             UpdateCore* core,
                             std::vector<proto::NnWeights> q_ensemble = {});

// The header alone: nn::ReadLearnerCheckpointHeader.

// Loads into `core` (which must have the checkpoint's architecture and the
// same train_p) and returns the header. The file's Q ensemble goes to
// q_ensemble when given (each member parsed as a network: InvalidArgument
// for another architecture than core's Q, bad tensors, or more bytes than
// one WeightsUpdate may carry), and is dropped otherwise.
StatusOr<proto::LearnerCheckpointHeader> LoadLearnerCheckpoint(
    const std::string& path, UpdateCore* core,
    std::vector<proto::NnWeights>* q_ensemble = nullptr);

}  // namespace xgdrl::learner

#endif  // XGDRL_LEARNER_CHECKPOINT_H_
