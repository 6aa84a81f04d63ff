// Turning what a request names into the networks' input: frames from the wire
// (PNG or raw gray, proto::Frame) into the stacked float state
// [frame][row][column] in [0, 1] and back into pixels. Pure functions;
// thread-safe.
#ifndef XGDRL_EXPLAINER_STATE_INPUT_H_
#define XGDRL_EXPLAINER_STATE_INPUT_H_

#include <cstdint>
#include <string>
#include <vector>

#include "common/status.h"
#include "google/protobuf/repeated_field.h"
#include "proto/wire.pb.h"

namespace xgdrl::explainer {

// Decodes exactly `depth` frames of size x size pixels (oldest first) into
// depth*size*size gray bytes. InvalidArgument on a wrong count, shape or
// encoding (the header is checked before any PNG is decompressed).
Status DecodeFrames(
    const google::protobuf::RepeatedPtrField<proto::Frame>& frames, int depth,
    int size, std::vector<uint8_t>* pixels);

// pixels / 255 as the network input.
std::vector<float> ToNetworkInput(const std::vector<uint8_t>& pixels);

// Appends `depth` PNG frames (size x size each) taken from `pixels`.
Status AppendPngFrames(const std::vector<uint8_t>& pixels, int depth, int size,
                       google::protobuf::RepeatedPtrField<proto::Frame>* out);

}  // namespace xgdrl::explainer

#endif  // XGDRL_EXPLAINER_STATE_INPUT_H_
