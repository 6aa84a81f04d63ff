#include "replay/selectors.h"

#include <cmath>
#include <vector>

#include "common/check.h"
#include "replay/sum_tree.h"

namespace xgdrl::replay {
namespace {

constexpr size_t kNotLive = static_cast<size_t>(-1);

// Dense list of live slots with O(1) insert, remove (swap with last) and
// uniform draw.
class LiveSet {
 public:
  explicit LiveSet(size_t capacity) : position_(capacity, kNotLive) {}
  bool Contains(size_t slot) const { return position_[slot] != kNotLive; }
  void Add(size_t slot) {
    if (Contains(slot)) return;
    position_[slot] = live_.size();
    live_.push_back(slot);
  }
  void Remove(size_t slot) {
    XG_CHECK(Contains(slot)) << "slot " << slot << " is not live";
    const size_t pos = position_[slot];
    live_[pos] = live_.back();
    position_[live_[pos]] = pos;
    live_.pop_back();
    position_[slot] = kNotLive;
  }
  size_t size() const { return live_.size(); }
  size_t Draw(std::mt19937_64* rng) const {
    std::uniform_int_distribution<size_t> pick(0, live_.size() - 1);
    return live_[pick(*rng)];
  }

 private:
  std::vector<size_t> position_;
  std::vector<size_t> live_;
};

class UniformSampler : public Sampler {
 public:
  explicit UniformSampler(size_t capacity) : live_(capacity) {}
  void Set(size_t slot, double) override { live_.Add(slot); }
  void Remove(size_t slot) override { live_.Remove(slot); }
  size_t size() const override { return live_.size(); }
  Pick Sample(std::mt19937_64* rng) const override {
    XG_CHECK(size() > 0) << "sampling an empty table";
    return {live_.Draw(rng), 1.0 / static_cast<double>(size())};
  }
  double MinProbability() const override {
    return 1.0 / static_cast<double>(size());
  }

 private:
  LiveSet live_;
};

class PrioritizedSampler : public Sampler {
 public:
  PrioritizedSampler(size_t capacity, double alpha)
      : tree_(capacity), live_(capacity), alpha_(alpha) {}
  void Set(size_t slot, double priority) override {
    XG_CHECK(priority >= 0 && std::isfinite(priority)) << priority;
    live_.Add(slot);
    tree_.Set(slot, std::pow(priority, alpha_));
  }
  void Remove(size_t slot) override {
    live_.Remove(slot);
    tree_.Clear(slot);
  }
  size_t size() const override { return live_.size(); }
  Pick Sample(std::mt19937_64* rng) const override {
    XG_CHECK(size() > 0) << "sampling an empty table";
    const double total = tree_.Total();
    if (total <= 0) return {live_.Draw(rng), 1.0 / static_cast<double>(size())};
    std::uniform_real_distribution<double> mass(0.0, total);
    const size_t slot = tree_.Find(mass(*rng));
    return {slot, tree_.Get(slot) / total};
  }
  double MinProbability() const override {
    const double total = tree_.Total();
    if (total <= 0) return 1.0 / static_cast<double>(size());
    return tree_.Min() / total;
  }

 private:
  SumTree tree_;
  LiveSet live_;
  double alpha_;
};

}  // namespace

std::unique_ptr<Sampler> MakeUniformSampler(size_t capacity) {
  return std::make_unique<UniformSampler>(capacity);
}

std::unique_ptr<Sampler> MakePrioritizedSampler(size_t capacity, double alpha) {
  return std::make_unique<PrioritizedSampler>(capacity, alpha);
}

}  // namespace xgdrl::replay
