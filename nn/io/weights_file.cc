#include "nn/io/weights_file.h"

#include <fcntl.h>
#include <unistd.h>

#include <array>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <sstream>

#include "nn/io/proto_convert.h"

namespace xgdrl::nn {
namespace {

constexpr char kMagic[8] = {'X', 'G', 'D', 'R', 'L', 'N', 'N', '\x01'};
constexpr size_t kHeaderSize = 24;

void PutU32(char* p, uint32_t v) { std::memcpy(p, &v, 4); }
void PutU64(char* p, uint64_t v) { std::memcpy(p, &v, 8); }
uint32_t GetU32(const char* p) {
  uint32_t v;
  std::memcpy(&v, p, 4);
  return v;
}
uint64_t GetU64(const char* p) {
  uint64_t v;
  std::memcpy(&v, p, 8);
  return v;
}

}  // namespace

Status WriteFramedFile(const std::string& path, PayloadKind kind,
                       const std::string& payload) {
  std::string bytes(kHeaderSize, '\0');
  std::memcpy(&bytes[0], kMagic, 8);
  PutU32(&bytes[8], static_cast<uint32_t>(kind));
  PutU32(&bytes[12], Crc32(payload));
  PutU64(&bytes[16], payload.size());
  bytes += payload;
  return WriteFileAtomically(path, bytes);
}

StatusOr<std::string> ReadFramedFile(const std::string& path,
                                     PayloadKind expected_kind) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return NotFoundError("cannot open " + path);
  std::ostringstream buf;
  buf << in.rdbuf();
  std::string bytes = buf.str();
  if (bytes.size() < kHeaderSize) {
    return DataLossError(path + ": truncated (" + std::to_string(bytes.size()) +
                         " bytes, shorter than the header)");
  }
  if (std::memcmp(bytes.data(), kMagic, 8) != 0) {
    return DataLossError(path + ": not an xgdrl nn file (bad magic)");
  }
  const uint32_t kind = GetU32(&bytes[8]);
  if (kind != static_cast<uint32_t>(expected_kind)) {
    return DataLossError(path + ": holds payload kind " + std::to_string(kind) +
                         ", expected " +
                         std::to_string(static_cast<uint32_t>(expected_kind)));
  }
  const uint32_t crc = GetU32(&bytes[12]);
  const uint64_t size = GetU64(&bytes[16]);
  if (bytes.size() - kHeaderSize != size) {
    return DataLossError(path + ": truncated or padded: header says " +
                         std::to_string(size) + " payload bytes, file has " +
                         std::to_string(bytes.size() - kHeaderSize));
  }
  std::string payload = bytes.substr(kHeaderSize);
  if (Crc32(payload) != crc) {
    return DataLossError(path + ": corrupt (CRC-32 mismatch)");
  }
  return payload;
}

Status SaveWeights(const std::string& path, const Network& net) {
  return WriteFramedFile(
      path, PayloadKind::kWeights,
      WeightsToProto(net, TensorEncoding::kRawBytes).SerializeAsString());
}

namespace {
StatusOr<proto::NnWeights> ReadWeights(const std::string& path) {
  XG_ASSIGN_OR_RETURN(std::string payload,
                      ReadFramedFile(path, PayloadKind::kWeights));
  proto::NnWeights w;
  if (!w.ParseFromString(payload)) {
    return DataLossError(path + ": payload is not a valid NnWeights");
  }
  return w;
}
}  // namespace

Status LoadWeights(const std::string& path, Network* net) {
  XG_ASSIGN_OR_RETURN(proto::NnWeights w, ReadWeights(path));
  return WeightsFromProto(w, net).WithContext(path);
}

StatusOr<std::unique_ptr<Network>> LoadNetwork(const std::string& path) {
  XG_ASSIGN_OR_RETURN(proto::NnWeights w, ReadWeights(path));
  auto net = NetworkFromProto(w);
  if (!net.ok()) return net.status().WithContext(path);
  return net;
}

Status SaveCheckpoint(const std::string& path, const Network& net,
                      const Adam& adam) {
  return WriteFramedFile(path, PayloadKind::kCheckpoint,
                         CheckpointToProto(net, adam).SerializeAsString());
}

Status LoadCheckpoint(const std::string& path, Network* net, Adam* adam) {
  XG_ASSIGN_OR_RETURN(std::string payload,
                      ReadFramedFile(path, PayloadKind::kCheckpoint));
  proto::NnCheckpoint c;
  if (!c.ParseFromString(payload)) {
    return DataLossError(path + ": payload is not a valid NnCheckpoint");
  }
  return CheckpointFromProto(c, net, adam).WithContext(path);
}

}  // namespace xgdrl::nn
