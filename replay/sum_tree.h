// A sum tree (with a min tree beside it) over `capacity` non-negative
// values, for proportional prioritised sampling: Set and Find are
// O(log capacity), Total and Min O(1). Not thread-safe.
#ifndef XGDRL_REPLAY_SUM_TREE_H_
#define XGDRL_REPLAY_SUM_TREE_H_

#include <cstddef>
#include <vector>

namespace xgdrl::replay {

class SumTree {
 public:
  // All leaves start empty (value 0).
  explicit SumTree(size_t capacity);

  size_t capacity() const { return capacity_; }
  // REQUIRES: index < capacity, value >= 0 and finite.
  void Set(size_t index, double value);
  // Empties a leaf (value 0).
  void Clear(size_t index);
  double Get(size_t index) const;
  double Total() const { return sum_[1]; }
  // Smallest positive leaf value (zero leaves are never drawn, so they do not
  // bound importance weights); +inf when there is none.
  double Min() const { return min_[1]; }
  // The leaf i with prefix(i) <= mass < prefix(i) + value(i), where
  // prefix(i) is the sum of leaves before i. REQUIRES: Total() > 0;
  // mass is clamped into [0, Total()).
  size_t Find(double mass) const;

 private:
  void Update(size_t index, double value, double min_value);

  size_t capacity_;
  size_t leaves_;            // power of two >= capacity
  std::vector<double> sum_;  // heap layout, root at 1
  std::vector<double> min_;
};

}  // namespace xgdrl::replay

#endif  // XGDRL_REPLAY_SUM_TREE_H_
