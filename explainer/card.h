// The explanation card: one PNG for people who would rather look than
// read. Top: the state's frames (oldest left), scaled up. Below: one row
// per action with two bars, the learning-based P (blue) and the rectified
// introspection P (orange), each with its value; the greedy action is
// highlighted in green and the asked action (why / why-not) outlined.
// Drawn with OpenCV. Pure apart from the output file; thread-safe.
#ifndef XGDRL_EXPLAINER_CARD_H_
#define XGDRL_EXPLAINER_CARD_H_

#include <cstdint>
#include <string>
#include <vector>

#include "common/status.h"
#include "proto/explain.pb.h"

namespace xgdrl::explainer {

// Draws the card as RGB (width x height x 3). InvalidArgument if the
// explanation has no actions or its frames do not decode as size x size.
Status RenderCard(const proto::Explanation& explanation, int frame_size,
                  std::vector<uint8_t>* rgb, int* width, int* height);

// RenderCard + PNG file. Unavailable if the file cannot be written.
Status WriteCard(const proto::Explanation& explanation, int frame_size,
                 const std::string& path);

}  // namespace xgdrl::explainer

#endif  // XGDRL_EXPLAINER_CARD_H_
