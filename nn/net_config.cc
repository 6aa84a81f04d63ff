#include "nn/net_config.h"

namespace xgdrl::nn {

bool NetConfig::operator==(const NetConfig& o) const {
  return in_channels == o.in_channels && in_size == o.in_size &&
         conv1_filters == o.conv1_filters && conv1_kernel == o.conv1_kernel &&
         conv1_stride == o.conv1_stride && conv2_filters == o.conv2_filters &&
         conv2_kernel == o.conv2_kernel && conv2_stride == o.conv2_stride &&
         hidden == o.hidden && num_actions == o.num_actions && head == o.head &&
         dueling == o.dueling;
}

std::string NetConfig::ToString() const {
  auto s = [](int v) { return std::to_string(v); };
  return s(in_channels) + "x" + s(in_size) + "x" + s(in_size) + " c" +
         s(conv1_filters) + "k" + s(conv1_kernel) + "s" + s(conv1_stride) +
         " c" + s(conv2_filters) + "k" + s(conv2_kernel) + "s" +
         s(conv2_stride) + " h" + s(hidden) + " a" + s(num_actions) +
         (head == HeadKind::kLinear ? " linear" : " sigmoid") +
         (dueling ? " dueling" : "");
}

NetConfig PaperQConfig() { return NetConfig{}; }

NetConfig PaperPConfig() {
  NetConfig c;
  c.head = HeadKind::kSigmoid;
  return c;
}

Status ValidateNetConfig(const NetConfig& c) {
  for (int v : {c.in_channels, c.in_size, c.conv1_filters, c.conv1_kernel,
                c.conv1_stride, c.conv2_filters, c.conv2_kernel, c.conv2_stride,
                c.hidden, c.num_actions}) {
    if (v <= 0) {
      return InvalidArgumentError("network sizes must be positive: " +
                                  c.ToString());
    }
  }
  if (c.in_size < c.conv1_kernel) {
    return InvalidArgumentError("input smaller than conv1 kernel: " +
                                c.ToString());
  }
  const int c1 = (c.in_size - c.conv1_kernel) / c.conv1_stride + 1;
  if (c1 < 2) return InvalidArgumentError("conv1 output < 2: " + c.ToString());
  const int p1 = c1 / 2;
  if (p1 < c.conv2_kernel) {
    return InvalidArgumentError("pool1 output smaller than conv2 kernel: " +
                                c.ToString());
  }
  const int c2 = (p1 - c.conv2_kernel) / c.conv2_stride + 1;
  if (c2 < 2) return InvalidArgumentError("conv2 output < 2: " + c.ToString());
  if (c.dueling && c.head != HeadKind::kLinear) {
    return InvalidArgumentError("a dueling head must be linear: " +
                                c.ToString());
  }
  return Status::Ok();
}

}  // namespace xgdrl::nn
