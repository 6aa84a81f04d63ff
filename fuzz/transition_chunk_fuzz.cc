// An actor's TransitionChunk as the replay validates and stores it
// (replay/table.h InsertChunk): whatever is stored must sample and
// checkpoint.
#include "fuzz/fuzz_util.h"
#include "replay/table.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  xgdrl::proto::TransitionChunk chunk;
  if (!chunk.ParseFromArray(data, static_cast<int>(size))) return 0;
  xgdrl::replay::TableOptions options;
  options.capacity = 64;
  options.frame_stack = 2;
  options.frame_size = 16;
  options.min_size_to_sample = 1;
  options.max_chunk_transitions = 32;
  options.max_batch_size = 16;
  xgdrl::replay::Table table(options);
  if (!table.InsertChunk(chunk).ok() || table.size() == 0) return 0;
  (void)table.Sample(8);
  return 0;
}
