// A replay checkpoint (replay/table.h RestoreCheckpoint) restored into a
// fresh table, as it is (the checksum check) and sealed with a valid
// checksum (the parser behind it); a restored table must then sample
// without failing checks.
#include <string>

#include "fuzz/fuzz_table.h"
#include "fuzz/fuzz_util.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string raw(reinterpret_cast<const char*>(data), size);
  const std::string sealed = xgdrl::replay::SealCheckpointBody(raw);
  for (const std::string* bytes : {&raw, &sealed}) {
    xgdrl::replay::Table table(xgdrl::fuzz::FuzzTableOptions());
    const std::string path = xgdrl::fuzz::WriteScratchFile(
        reinterpret_cast<const uint8_t*>(bytes->data()), bytes->size());
    if (table.RestoreCheckpoint(path).ok() && table.size() > 0) {
      (void)table.Sample(8);
    }
  }
  return 0;
}
