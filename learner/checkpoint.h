// Learner checkpoints: everything --resume needs to continue bit-for-bit:
// Q and P parameters with their Adam state (m, v, step), both target
// networks, and the counters (proto LearnerCheckpointHeader in
// proto/wire.proto).
//
// File: "XGLRCKP1", uint64 payload size, uint32 CRC-32 of the payload (both
// little-endian), then the payload: length-delimited LearnerCheckpointHeader,
// NnCheckpoint(Q), NnWeights(Q target) and, if header.has_p,
// NnCheckpoint(P), NnWeights(P target) (tensors as raw float32 bytes). The
// header also records the run's RunConfig, so a checkpoint describes its
// own architecture (xgdrl-eval needs no --config).
// Written atomically (temp file, fsync, rename: nn/io/weights_file.h), so a
// crash leaves the previous checkpoint intact.
//
// Load checks magic, size, CRC, format, architecture and tensor shapes
// (DataLoss / InvalidArgument / FailedPrecondition); on an error the core
// may be partly loaded and must not be used. Blocking file I/O.
#ifndef XGDRL_LEARNER_CHECKPOINT_H_
#define XGDRL_LEARNER_CHECKPOINT_H_

#include <string>

#include "common/status.h"
#include "learner/update_core.h"
#include "proto/wire.pb.h"

namespace xgdrl::learner {

inline constexpr uint32_t kLearnerCheckpointFormat = 1;

// header.format_version and has_p are filled in here.
Status SaveLearnerCheckpoint(const std::string& path,
                             proto::LearnerCheckpointHeader header,
                             UpdateCore* core);

// The header alone (magic, size, CRC and format checked; networks not
// parsed): counters and, in files written since it was added, the training
// run's RunConfig.
StatusOr<proto::LearnerCheckpointHeader> ReadLearnerCheckpointHeader(
    const std::string& path);

// Loads into `core` (which must have the checkpoint's architecture and the
// same train_p) and returns the header.
StatusOr<proto::LearnerCheckpointHeader> LoadLearnerCheckpoint(
    const std::string& path, UpdateCore* core);

}  // namespace xgdrl::learner

#endif  // XGDRL_LEARNER_CHECKPOINT_H_
