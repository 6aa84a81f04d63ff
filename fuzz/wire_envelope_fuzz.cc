// The wire Envelope every server decodes first (transport/envelope.h): an
// accepted envelope must re-encode and decode to the same bytes.
#include <cstdlib>

#include "transport/envelope.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using xgdrl::transport::DecodeEnvelope;
  auto e = DecodeEnvelope(data, size, 1 << 20);
  if (!e.ok()) return 0;
  const std::string again = xgdrl::transport::EncodeEnvelope(*e);
  auto e2 = DecodeEnvelope(again.data(), again.size(), 1 << 21);
  if (!e2.ok() || e2->SerializeAsString() != e->SerializeAsString()) {
    std::abort();
  }
  return 0;
}
