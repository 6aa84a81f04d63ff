// The RunConfig text every role reads (transport/config_loader.h), then the
// validation every role runs on it.
#include <string>

#include "transport/config_loader.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  auto config = xgdrl::transport::ParseRunConfig(text, "fuzz");
  if (config.ok()) (void)xgdrl::transport::ValidateRunConfig(*config);
  return 0;
}
