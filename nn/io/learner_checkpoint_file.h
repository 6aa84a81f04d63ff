// The learner checkpoint file as a container, without a trainer: what
// learner/checkpoint.h writes from and loads into an UpdateCore, and what
// xgdrl-eval and the tools read the agent's networks from.
//
// File: "XGLRCKP1", uint64 payload size, uint32 CRC-32 of the payload (both
// little-endian), then the payload: length-delimited LearnerCheckpointHeader
// (proto/wire.proto), then per network the online NnCheckpoint (parameters
// and Adam state) and the target NnWeights: Q always, the paper's P if
// header.has_p, the success network if header.has_p_success; then
// header.q_ensemble_members NnWeights, the Q ensemble's further members
// (format 2; at most kMaxQEnsembleMembers, each with an architecture).
// Written atomically (WriteFileAtomically). Reads check magic, size, CRC,
// format version and that the header's flags match the networks present
// (NotFound / DataLoss). Blocking file I/O; thread-compatible.
#ifndef XGDRL_NN_IO_LEARNER_CHECKPOINT_FILE_H_
#define XGDRL_NN_IO_LEARNER_CHECKPOINT_FILE_H_

#include <optional>
#include <string>
#include <vector>

#include "common/status.h"
#include "proto/nn.pb.h"
#include "proto/wire.pb.h"

namespace xgdrl::nn {

// Format 2 is format 1 with a Q ensemble after the networks; a file without
// one is written as format 1, so older readers refuse only ensembles.
inline constexpr uint32_t kLearnerCheckpointFormat = 1;
inline constexpr uint32_t kLearnerCheckpointFormatEnsemble = 2;
// At most this many further Q-networks in a file (DataLoss above).
inline constexpr uint32_t kMaxQEnsembleMembers = 64;

struct CheckpointedNetwork {
  proto::NnCheckpoint online;  // parameters + Adam state
  proto::NnWeights target;
};

struct LearnerCheckpointFile {
  proto::LearnerCheckpointHeader header;
  CheckpointedNetwork q;
  std::optional<CheckpointedNetwork> p;        // the paper's P
  std::optional<CheckpointedNetwork> success;  // the success network
  // Further Q-networks the policy averages with q's online one (weights
  // only: nothing trains them).
  std::vector<proto::NnWeights> q_ensemble;
};

// Sets header.format_version, has_p, has_p_success and q_ensemble_members
// from `file`; InvalidArgument for more than kMaxQEnsembleMembers members.
Status WriteLearnerCheckpointFile(const std::string& path,
                                  LearnerCheckpointFile file);
StatusOr<LearnerCheckpointFile> ReadLearnerCheckpointFile(
    const std::string& path);
// The header alone (the networks are not parsed).
StatusOr<proto::LearnerCheckpointHeader> ReadLearnerCheckpointHeader(
    const std::string& path);

}  // namespace xgdrl::nn

#endif  // XGDRL_NN_IO_LEARNER_CHECKPOINT_FILE_H_
