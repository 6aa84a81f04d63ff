// The explainer's request envelope (monitoring/explain_wire.h), as decoded
// by xgdrl-explainer and its clients.
#include "monitoring/explain_wire.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  auto e = xgdrl::monitoring::DecodeExplainEnvelope(data, size, 1 << 20);
  if (e.ok()) (void)xgdrl::monitoring::EncodeExplainEnvelope(*e);
  return 0;
}
