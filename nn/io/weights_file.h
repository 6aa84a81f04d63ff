// Weight files and checkpoints on disk.
//
// File layout (little-endian):
//   bytes 0..7    magic "XGDRLNN\x01"
//   bytes 8..11   payload kind: 1 = NnWeights, 2 = NnCheckpoint
//   bytes 12..15  CRC-32 (IEEE) of the payload
//   bytes 16..23  payload size in bytes
//   bytes 24..    the serialized proto
// so a truncated or corrupted file is reported as DataLoss (protobuf parsing
// alone accepts many truncations at field boundaries).
//
// Writes are atomic: the bytes go to "<path>.tmp.<pid>", are fsync'ed and
// renamed over path, so readers see the old file or the new one, never a
// partial one. Blocking file I/O; thread-compatible (no shared state).
#ifndef XGDRL_NN_IO_WEIGHTS_FILE_H_
#define XGDRL_NN_IO_WEIGHTS_FILE_H_

#include <memory>
#include <string>

#include "common/atomic_file.h"
#include "common/status.h"
#include "nn/adam.h"
#include "nn/network.h"
#include "proto/nn.pb.h"

namespace xgdrl::nn {

enum class PayloadKind : uint32_t { kWeights = 1, kCheckpoint = 2 };

// Framing helpers (exposed for tests and other file kinds; the atomic
// write and the CRC are common/atomic_file.h's).
StatusOr<std::string> ReadFramedFile(const std::string& path,
                                     PayloadKind expected_kind);
Status WriteFramedFile(const std::string& path, PayloadKind kind,
                       const std::string& payload);

// NotFound if the file is missing; DataLoss if truncated, corrupt or of the
// wrong kind; the conversion errors of nn/io/proto_convert.h otherwise.
Status SaveWeights(const std::string& path, const Network& net);
Status LoadWeights(const std::string& path, Network* net);
StatusOr<std::unique_ptr<Network>> LoadNetwork(const std::string& path);

Status SaveCheckpoint(const std::string& path, const Network& net,
                      const Adam& adam);
Status LoadCheckpoint(const std::string& path, Network* net, Adam* adam);

}  // namespace xgdrl::nn

#endif  // XGDRL_NN_IO_WEIGHTS_FILE_H_
