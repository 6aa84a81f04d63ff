#include "nn/types.h"

namespace xgdrl::nn {

std::string Shape::ToString() const {
  return std::to_string(c) + "x" + std::to_string(h) + "x" + std::to_string(w);
}

}  // namespace xgdrl::nn
