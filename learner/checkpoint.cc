#include "learner/checkpoint.h"

#include <google/protobuf/io/zero_copy_stream_impl_lite.h>
#include <google/protobuf/util/delimited_message_util.h>

#include <cerrno>
#include <cstring>
#include <fstream>
#include <iterator>

#include "nn/io/proto_convert.h"
#include "nn/io/weights_file.h"
#include "proto/nn.pb.h"

namespace xgdrl::learner {
namespace {

constexpr char kMagic[8] = {'X', 'G', 'L', 'R', 'C', 'K', 'P', '1'};
constexpr size_t kPrefixBytes = 8 + 8 + 4;

void PutLittleEndian(uint64_t v, int bytes, std::string* out) {
  for (int i = 0; i < bytes; ++i)
    out->push_back(static_cast<char>(v >> (8 * i)));
}

uint64_t GetLittleEndian(const char* p, int bytes) {
  uint64_t v = 0;
  for (int i = 0; i < bytes; ++i) {
    v |= uint64_t{static_cast<unsigned char>(p[i])} << (8 * i);
  }
  return v;
}

using google::protobuf::util::ParseDelimitedFromZeroCopyStream;
using google::protobuf::util::SerializeDelimitedToZeroCopyStream;

// The verified payload of a checkpoint file (magic, size and CRC checked).
StatusOr<std::string> ReadPayload(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return NotFoundError("cannot open checkpoint " + path);
  const std::string file((std::istreambuf_iterator<char>(in)),
                         std::istreambuf_iterator<char>());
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
  if (nn::Crc32(payload) != crc) {
    return DataLossError(path + " fails its CRC check");
  }
  return payload;
}

Status ParseHeader(const std::string& path,
                   google::protobuf::io::ZeroCopyInputStream* stream,
                   proto::LearnerCheckpointHeader* header) {
  const bool ok = ParseDelimitedFromZeroCopyStream(header, stream, nullptr);
  if (!ok || header->format_version() != kLearnerCheckpointFormat) {
    return DataLossError(path + ": unknown checkpoint format " +
                         std::to_string(header->format_version()));
  }
  return Status::Ok();
}

}  // namespace

Status SaveLearnerCheckpoint(const std::string& path,
                             proto::LearnerCheckpointHeader header,
                             UpdateCore* core) {
  header.set_format_version(kLearnerCheckpointFormat);
  header.set_has_p(core->has_p());
  header.set_has_p_success(core->has_s());
  std::string payload;
  {
    google::protobuf::io::StringOutputStream out(&payload);
    bool ok = SerializeDelimitedToZeroCopyStream(header, &out);
    ok = ok &&
         SerializeDelimitedToZeroCopyStream(
             nn::CheckpointToProto(core->q(), core->q_trainer().adam()), &out);
    ok = ok && SerializeDelimitedToZeroCopyStream(
                   nn::WeightsToProto(core->q_target(),
                                      nn::TensorEncoding::kRawBytes),
                   &out);
    if (core->has_p()) {
      ok = ok && SerializeDelimitedToZeroCopyStream(
                     nn::CheckpointToProto(core->p(), core->p_trainer().adam()),
                     &out);
      ok = ok && SerializeDelimitedToZeroCopyStream(
                     nn::WeightsToProto(core->p_target(),
                                        nn::TensorEncoding::kRawBytes),
                     &out);
    }
    if (core->has_s()) {
      ok = ok && SerializeDelimitedToZeroCopyStream(
                     nn::CheckpointToProto(core->s(), core->s_trainer().adam()),
                     &out);
      ok = ok && SerializeDelimitedToZeroCopyStream(
                     nn::WeightsToProto(core->s_target(),
                                        nn::TensorEncoding::kRawBytes),
                     &out);
    }
    if (!ok) return InternalError("cannot serialize the learner checkpoint");
  }
  std::string file(kMagic, sizeof(kMagic));
  PutLittleEndian(payload.size(), 8, &file);
  PutLittleEndian(nn::Crc32(payload), 4, &file);
  file += payload;
  return nn::WriteFileAtomically(path, file);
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

StatusOr<proto::LearnerCheckpointHeader> LoadLearnerCheckpoint(
    const std::string& path, UpdateCore* core) {
  XG_ASSIGN_OR_RETURN(const std::string payload, ReadPayload(path));
  google::protobuf::io::ArrayInputStream stream(
      payload.data(), static_cast<int>(payload.size()));
  proto::LearnerCheckpointHeader header;
  XG_RETURN_IF_ERROR(ParseHeader(path, &stream, &header));
  proto::NnCheckpoint q, p, sp;
  proto::NnWeights q_target, p_target, sp_target;
  if (header.has_p() != core->has_p()) {
    return FailedPreconditionError(
        path + (header.has_p()
                    ? " has a P-network but learner.train_p is off"
                    : " has no P-network but learner.train_p is on"));
  }
  if (header.has_p_success() != core->has_s()) {
    return FailedPreconditionError(
        path + (header.has_p_success()
                    ? " has a success network but learner.success_p.train "
                      "is off"
                    : " has no success network but learner.success_p.train "
                      "is on"));
  }
  bool ok = ParseDelimitedFromZeroCopyStream(&q, &stream, nullptr) &&
            ParseDelimitedFromZeroCopyStream(&q_target, &stream, nullptr);
  if (ok && header.has_p()) {
    ok = ParseDelimitedFromZeroCopyStream(&p, &stream, nullptr) &&
         ParseDelimitedFromZeroCopyStream(&p_target, &stream, nullptr);
  }
  if (ok && header.has_p_success()) {
    ok = ParseDelimitedFromZeroCopyStream(&sp, &stream, nullptr) &&
         ParseDelimitedFromZeroCopyStream(&sp_target, &stream, nullptr);
  }
  if (!ok) return DataLossError(path + ": cannot parse the networks");
  XG_RETURN_IF_ERROR(
      nn::CheckpointFromProto(q, &core->q(), &core->q_trainer().adam()));
  XG_RETURN_IF_ERROR(nn::WeightsFromProto(q_target, &core->q_target()));
  if (header.has_p()) {
    XG_RETURN_IF_ERROR(
        nn::CheckpointFromProto(p, &core->p(), &core->p_trainer().adam()));
    XG_RETURN_IF_ERROR(nn::WeightsFromProto(p_target, &core->p_target()));
  }
  if (header.has_p_success()) {
    XG_RETURN_IF_ERROR(
        nn::CheckpointFromProto(sp, &core->s(), &core->s_trainer().adam()));
    XG_RETURN_IF_ERROR(nn::WeightsFromProto(sp_target, &core->s_target()));
  }
  return header;
}

}  // namespace xgdrl::learner
