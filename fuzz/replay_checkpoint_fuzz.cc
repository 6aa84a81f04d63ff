// A replay checkpoint (replay/table.h RestoreCheckpoint) restored into a
// fresh table; a restored table must then sample without failing checks.
#include "fuzz/fuzz_util.h"
#include "replay/table.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  xgdrl::replay::TableOptions options;
  options.capacity = 64;
  options.frame_stack = 2;
  options.frame_size = 16;
  options.min_size_to_sample = 1;
  options.max_batch_size = 16;
  xgdrl::replay::Table table(options);
  if (table.RestoreCheckpoint(xgdrl::fuzz::WriteScratchFile(data, size)).ok() &&
      table.size() > 0) {
    (void)table.Sample(8);
  }
  return 0;
}
