#include "nn/io/learner_checkpoint_file.h"

#include <google/protobuf/io/zero_copy_stream_impl_lite.h>
#include <google/protobuf/util/delimited_message_util.h>

#include <cstring>

#include "common/file_read.h"
#include "nn/io/weights_file.h"

namespace xgdrl::nn {
namespace {

using google::protobuf::util::ParseDelimitedFromZeroCopyStream;
using google::protobuf::util::SerializeDelimitedToZeroCopyStream;

constexpr char kMagic[8] = {'X', 'G', 'L', 'R', 'C', 'K', 'P', '1'};
constexpr size_t kPrefixBytes = 8 + 8 + 4;
// Far above any network here (the solve preset's Q with Adam: ~40 MB).
constexpr size_t kMaxFileBytes = size_t{1} << 30;

void PutLittleEndian(uint64_t v, int bytes, std::string* out) {
  for (int i = 0; i < bytes; ++i) {
    out->push_back(static_cast<char>(v >> (8 * i)));
  }
}

uint64_t GetLittleEndian(const char* p, int bytes) {
  uint64_t v = 0;
  for (int i = 0; i < bytes; ++i) {
    v |= uint64_t{static_cast<unsigned char>(p[i])} << (8 * i);
  }
  return v;
}

// The verified payload (magic, size and CRC checked).
StatusOr<std::string> ReadPayload(const std::string& path) {
  StatusOr<std::string> read = ReadSmallRegularFile(path, kMaxFileBytes);
  if (!read.ok()) return read.status().WithContext("cannot open checkpoint");
  const std::string& file = *read;
  if (file.size() < kPrefixBytes ||
      std::memcmp(file.data(), kMagic, sizeof(kMagic)) != 0) {
    return DataLossError(path + " is not a learner checkpoint");
  }
  const uint64_t size = GetLittleEndian(file.data() + 8, 8);
  const uint32_t crc =
      static_cast<uint32_t>(GetLittleEndian(file.data() + 16, 4));
  if (size != file.size() - kPrefixBytes) {
    return DataLossError(path + " is truncated");
  }
  std::string payload = file.substr(kPrefixBytes);
  if (Crc32(payload) != crc) {
    return DataLossError(path + " fails its CRC check");
  }
  return payload;
}

Status ParseHeader(const std::string& path,
                   google::protobuf::io::ZeroCopyInputStream* stream,
                   proto::LearnerCheckpointHeader* header) {
  const bool ok = ParseDelimitedFromZeroCopyStream(header, stream, nullptr);
  if (!ok || (header->format_version() != kLearnerCheckpointFormat &&
              header->format_version() != kLearnerCheckpointFormatEnsemble)) {
    return DataLossError(path + ": unknown checkpoint format " +
                         std::to_string(header->format_version()));
  }
  const uint32_t members = header->q_ensemble_members();
  if ((members > 0) !=
          (header->format_version() == kLearnerCheckpointFormatEnsemble) ||
      members > kMaxQEnsembleMembers) {
    return DataLossError(path + ": a format " +
                         std::to_string(header->format_version()) +
                         " checkpoint with a Q ensemble of " +
                         std::to_string(members) + " members");
  }
  return Status::Ok();
}

bool WriteNetwork(const CheckpointedNetwork& n,
                  google::protobuf::io::ZeroCopyOutputStream* out) {
  return SerializeDelimitedToZeroCopyStream(n.online, out) &&
         SerializeDelimitedToZeroCopyStream(n.target, out);
}

bool ReadNetwork(google::protobuf::io::ZeroCopyInputStream* in,
                 CheckpointedNetwork* n) {
  return ParseDelimitedFromZeroCopyStream(&n->online, in, nullptr) &&
         ParseDelimitedFromZeroCopyStream(&n->target, in, nullptr);
}

}  // namespace

Status WriteLearnerCheckpointFile(const std::string& path,
                                  LearnerCheckpointFile file) {
  if (file.q_ensemble.size() > kMaxQEnsembleMembers) {
    return InvalidArgumentError(
        "a Q ensemble of " + std::to_string(file.q_ensemble.size()) +
        " members; at most " + std::to_string(kMaxQEnsembleMembers));
  }
  file.header.set_format_version(file.q_ensemble.empty()
                                     ? kLearnerCheckpointFormat
                                     : kLearnerCheckpointFormatEnsemble);
  file.header.set_has_p(file.p.has_value());
  file.header.set_has_p_success(file.success.has_value());
  file.header.set_q_ensemble_members(
      static_cast<uint32_t>(file.q_ensemble.size()));
  std::string payload;
  {
    google::protobuf::io::StringOutputStream out(&payload);
    bool ok = SerializeDelimitedToZeroCopyStream(file.header, &out) &&
              WriteNetwork(file.q, &out);
    if (ok && file.p.has_value()) ok = WriteNetwork(*file.p, &out);
    if (ok && file.success.has_value()) ok = WriteNetwork(*file.success, &out);
    for (const proto::NnWeights& member : file.q_ensemble) {
      ok = ok && SerializeDelimitedToZeroCopyStream(member, &out);
    }
    if (!ok) return InternalError("cannot serialize the learner checkpoint");
  }
  std::string bytes(kMagic, sizeof(kMagic));
  PutLittleEndian(payload.size(), 8, &bytes);
  PutLittleEndian(Crc32(payload), 4, &bytes);
  bytes += payload;
  return WriteFileAtomically(path, bytes);
}

StatusOr<LearnerCheckpointFile> ReadLearnerCheckpointFile(
    const std::string& path) {
  XG_ASSIGN_OR_RETURN(const std::string payload, ReadPayload(path));
  google::protobuf::io::ArrayInputStream stream(
      payload.data(), static_cast<int>(payload.size()));
  LearnerCheckpointFile file;
  XG_RETURN_IF_ERROR(ParseHeader(path, &stream, &file.header));
  bool ok = ReadNetwork(&stream, &file.q);
  if (ok && file.header.has_p()) {
    ok = ReadNetwork(&stream, &file.p.emplace());
  }
  if (ok && file.header.has_p_success()) {
    ok = ReadNetwork(&stream, &file.success.emplace());
  }
  // ParseHeader bounded the count; a member without an architecture is not
  // a network.
  for (uint32_t i = 0; ok && i < file.header.q_ensemble_members(); ++i) {
    proto::NnWeights& member = file.q_ensemble.emplace_back();
    ok = ParseDelimitedFromZeroCopyStream(&member, &stream, nullptr) &&
         member.has_architecture();
  }
  if (!ok) return DataLossError(path + ": cannot parse the networks");
  return file;
}

StatusOr<proto::LearnerCheckpointHeader> ReadLearnerCheckpointHeader(
    const std::string& path) {
  XG_ASSIGN_OR_RETURN(const std::string payload, ReadPayload(path));
  google::protobuf::io::ArrayInputStream stream(
      payload.data(), static_cast<int>(payload.size()));
  proto::LearnerCheckpointHeader header;
  XG_RETURN_IF_ERROR(ParseHeader(path, &stream, &header));
  return header;
}

}  // namespace xgdrl::nn
