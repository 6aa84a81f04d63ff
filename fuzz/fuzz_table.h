// The replay table shape of the replay fuzz targets and of their seeds
// (xgdrl-fuzz-seeds): small, so that every input is cheap.
#ifndef XGDRL_FUZZ_FUZZ_TABLE_H_
#define XGDRL_FUZZ_FUZZ_TABLE_H_

#include "replay/table.h"

namespace xgdrl::fuzz {

inline replay::TableOptions FuzzTableOptions() {
  replay::TableOptions o;
  o.capacity = 64;
  o.state.frame_stack = 2;
  o.state.frame_size = 16;
  o.min_size_to_sample = 1;
  o.max_chunk_transitions = 32;
  o.max_batch_size = 16;
  return o;
}

}  // namespace xgdrl::fuzz

#endif  // XGDRL_FUZZ_FUZZ_TABLE_H_
