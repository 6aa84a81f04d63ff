// Conversion between nn types and proto/nn.proto messages. The only nn code
// that sees protobuf (library xgdrl_nn_proto).
//
// Loading is strict and all-or-nothing: the format version must be known,
// the architecture must equal the network's, every parameter tensor must be
// present exactly once with the expected shape and element count, and no
// unknown tensor may appear. On any error the target network (and Adam) is
// left unchanged and the Status says what did not match.
#ifndef XGDRL_NN_IO_PROTO_CONVERT_H_
#define XGDRL_NN_IO_PROTO_CONVERT_H_

#include <cstdint>
#include <memory>

#include "common/status.h"
#include "nn/adam.h"
#include "nn/net_config.h"
#include "nn/network.h"
#include "proto/nn.pb.h"

namespace xgdrl::nn {

inline constexpr uint32_t kNnFormatVersion = 1;

enum class TensorEncoding {
  kPackedFloat,  // NnTensor.data (repeated float)
  kRawBytes,     // NnTensor.raw (little-endian float32 bytes)
};

proto::NnArchitecture ArchitectureToProto(const NetConfig& config);
// InvalidArgument if the described network is not valid.
StatusOr<NetConfig> ArchitectureFromProto(const proto::NnArchitecture& arch);

proto::NnWeights WeightsToProto(
    const Network& net, TensorEncoding encoding = TensorEncoding::kPackedFloat,
    uint64_t version = 0);
// Loads into an existing network; FailedPrecondition on an architecture
// mismatch, InvalidArgument/DataLoss on bad tensors.
Status WeightsFromProto(const proto::NnWeights& weights, Network* net);
// Builds a network with the message's architecture and loads it.
StatusOr<std::unique_ptr<Network>> NetworkFromProto(
    const proto::NnWeights& weights);

// Parameters plus Adam state (m, v, step) of one network.
proto::NnCheckpoint CheckpointToProto(
    const Network& net, const Adam& adam,
    TensorEncoding encoding = TensorEncoding::kRawBytes);
Status CheckpointFromProto(const proto::NnCheckpoint& checkpoint, Network* net,
                           Adam* adam);

}  // namespace xgdrl::nn

#endif  // XGDRL_NN_IO_PROTO_CONVERT_H_
