// Eviction for the bounded peer tables (replay streams, learner stats
// streams, the explainer's ledger and live actors): when a new key arrives
// at a full map, the entry seen least recently goes.
#ifndef XGDRL_COMMON_LEAST_RECENT_H_
#define XGDRL_COMMON_LEAST_RECENT_H_

namespace xgdrl {

// Erases the entry with the smallest stamp(value); nothing on an empty map.
// O(size): meant for tables of a few thousand entries that evict only when
// a new key arrives.
template <typename Map, typename Stamp>
void EraseLeastRecent(Map* map, Stamp stamp) {
  auto oldest = map->begin();
  for (auto it = map->begin(); it != map->end(); ++it) {
    if (stamp(it->second) < stamp(oldest->second)) oldest = it;
  }
  if (oldest != map->end()) map->erase(oldest);
}

}  // namespace xgdrl

#endif  // XGDRL_COMMON_LEAST_RECENT_H_
