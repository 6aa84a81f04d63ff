// A track file (env/track_io.h), as xgdrl-env, the actors and the
// explainer's snapshots read it.
#include <string>

#include "env/track_io.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string json(reinterpret_cast<const char*>(data), size);
  (void)xgdrl::env::ParseTrackJson(json, "fuzz");
  return 0;
}
