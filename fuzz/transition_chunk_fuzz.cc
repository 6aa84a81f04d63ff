// An actor's TransitionChunk as the replay validates and stores it
// (replay/table.h InsertChunk): whatever is stored must sample.
#include "fuzz/fuzz_table.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  xgdrl::proto::TransitionChunk chunk;
  if (!chunk.ParseFromArray(data, static_cast<int>(size))) return 0;
  xgdrl::replay::Table table(xgdrl::fuzz::FuzzTableOptions());
  if (!table.InsertChunk(chunk).ok() || table.size() == 0) return 0;
  (void)table.Sample(8);
  return 0;
}
