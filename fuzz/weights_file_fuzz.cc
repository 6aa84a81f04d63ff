// A weights file (nn/io/weights_file.h): framing, CRC, architecture and
// tensor shapes are checked before any network is built from it.
#include "fuzz/fuzz_util.h"
#include "nn/io/weights_file.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  (void)xgdrl::nn::LoadNetwork(xgdrl::fuzz::WriteScratchFile(data, size));
  return 0;
}
