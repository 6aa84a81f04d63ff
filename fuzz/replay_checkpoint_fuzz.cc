// A replay checkpoint (replay/table.h RestoreCheckpoint) restored into a
// fresh table; a restored table must then sample without failing checks.
#include "fuzz/fuzz_table.h"
#include "fuzz/fuzz_util.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  xgdrl::replay::Table table(xgdrl::fuzz::FuzzTableOptions());
  if (table.RestoreCheckpoint(xgdrl::fuzz::WriteScratchFile(data, size)).ok() &&
      table.size() > 0) {
    (void)table.Sample(8);
  }
  return 0;
}
