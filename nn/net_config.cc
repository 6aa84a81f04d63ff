#include "nn/net_config.h"

#include <algorithm>

namespace xgdrl::nn {
namespace {

constexpr int kMaxConvs = 8;

}  // namespace

bool NetConfig::operator==(const NetConfig& o) const {
  return in_channels == o.in_channels && in_size == o.in_size &&
         convs == o.convs && hidden == o.hidden &&
         extra_inputs == o.extra_inputs && extras_to_head == o.extras_to_head &&
         num_actions == o.num_actions && head == o.head && dueling == o.dueling;
}

std::string NetConfig::ToString() const {
  auto s = [](int v) { return std::to_string(v); };
  std::string out = s(in_channels) + "x" + s(in_size) + "x" + s(in_size);
  for (const ConvSpec& c : convs) {
    out += " c" + s(c.filters) + "k" + s(c.kernel) + "s" + s(c.stride) +
           (c.pool ? "p" : "");
  }
  if (extra_inputs > 0) out += " +" + s(extra_inputs);
  out += " h" + s(hidden);
  if (extras_to_head) out += " +" + s(extra_inputs);
  return out + " a" + s(num_actions) +
         (head == HeadKind::kLinear ? " linear" : " sigmoid") +
         (dueling ? " dueling" : "");
}

NetConfig PaperQConfig() { return NetConfig{}; }

NetConfig PaperPConfig() {
  NetConfig c;
  c.head = HeadKind::kSigmoid;
  return c;
}

NetConfig NatureQConfig() {
  NetConfig c;
  c.in_channels = 4;
  c.convs = {{32, 8, 4, false}, {64, 4, 2, false}, {64, 3, 1, false}};
  c.hidden = 512;
  return c;
}

int ConvOutputSize(const NetConfig& config, size_t i) {
  int size = config.in_size;
  for (size_t j = 0; j <= i && j < config.convs.size(); ++j) {
    const ConvSpec& c = config.convs[j];
    size = (size - c.kernel) / c.stride + 1;
    if (c.pool) size /= 2;
  }
  return size;
}

Status ValidateNetConfig(const NetConfig& c) {
  if (c.convs.empty() || c.convs.size() > kMaxConvs) {
    return InvalidArgumentError("a network needs 1 to " +
                                std::to_string(kMaxConvs) +
                                " convolutions: " + c.ToString());
  }
  for (int v : {c.in_channels, c.in_size, c.hidden, c.num_actions}) {
    if (v <= 0) {
      return InvalidArgumentError("network sizes must be positive: " +
                                  c.ToString());
    }
  }
  if (c.extra_inputs < 0 || c.extra_inputs > 64) {
    return InvalidArgumentError("extra_inputs must be in [0, 64]: " +
                                c.ToString());
  }
  if (c.extras_to_head && c.extra_inputs == 0) {
    return InvalidArgumentError("extras_to_head needs extra_inputs > 0: " +
                                c.ToString());
  }
  int size = c.in_size;
  for (size_t i = 0; i < c.convs.size(); ++i) {
    const ConvSpec& conv = c.convs[i];
    const std::string where = "conv" + std::to_string(i + 1);
    if (conv.filters <= 0 || conv.kernel <= 0 || conv.stride <= 0) {
      return InvalidArgumentError(where +
                                  " sizes must be positive: " + c.ToString());
    }
    if (size < conv.kernel) {
      return InvalidArgumentError(
          where + " input smaller than its kernel: " + c.ToString());
    }
    size = (size - conv.kernel) / conv.stride + 1;
    if (conv.pool) {
      if (size < 2) {
        return InvalidArgumentError(
            where + " output < 2 before its pool: " + c.ToString());
      }
      size /= 2;
    }
  }
  if (c.dueling && c.head != HeadKind::kLinear) {
    return InvalidArgumentError("a dueling head must be linear: " +
                                c.ToString());
  }
  return Status::Ok();
}

float TimeLeftFraction(uint32_t agent_step, uint32_t frame_skip,
                       uint32_t max_frames) {
  if (max_frames == 0) return 1.0f;
  const double used = static_cast<double>(agent_step) * frame_skip / max_frames;
  return static_cast<float>(std::max(0.0, 1.0 - used));
}

}  // namespace xgdrl::nn
