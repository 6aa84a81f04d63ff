#include "replay/sum_tree.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "common/check.h"

namespace xgdrl::replay {
namespace {
constexpr double kInf = std::numeric_limits<double>::infinity();
}

SumTree::SumTree(size_t capacity) : capacity_(capacity), leaves_(1) {
  XG_CHECK(capacity >= 1) << "empty sum tree";
  while (leaves_ < capacity) leaves_ *= 2;
  sum_.assign(2 * leaves_, 0.0);
  min_.assign(2 * leaves_, kInf);
}

void SumTree::Set(size_t index, double value) {
  XG_CHECK(value >= 0 && std::isfinite(value)) << "priority " << value;
  Update(index, value, value > 0 ? value : kInf);
}

void SumTree::Clear(size_t index) { Update(index, 0.0, kInf); }

double SumTree::Get(size_t index) const {
  XG_CHECK(index < capacity_) << index;
  return sum_[leaves_ + index];
}

void SumTree::Update(size_t index, double value, double min_value) {
  XG_CHECK(index < capacity_) << index << " >= " << capacity_;
  size_t node = leaves_ + index;
  sum_[node] = value;
  min_[node] = min_value;
  for (node /= 2; node >= 1; node /= 2) {
    sum_[node] = sum_[2 * node] + sum_[2 * node + 1];
    min_[node] = std::min(min_[2 * node], min_[2 * node + 1]);
  }
}

size_t SumTree::Find(double mass) const {
  XG_CHECK(Total() > 0) << "sampling an empty sum tree";
  mass = std::clamp(mass, 0.0, Total());
  size_t node = 1;
  while (node < leaves_) {
    const size_t left = 2 * node;
    // Go right only into a non-empty subtree, so rounding at the edge never
    // selects an empty leaf.
    if (mass >= sum_[left] && sum_[left + 1] > 0) {
      mass -= sum_[left];
      node = left + 1;
    } else {
      node = left;
    }
  }
  return node - leaves_;
}

}  // namespace xgdrl::replay
