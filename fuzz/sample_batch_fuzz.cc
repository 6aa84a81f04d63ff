// A SampleBatch as the learner decodes it (learner/batch_decoder.h): frame
// indices, actions, weights and frames are checked before any state is
// built.
#include "learner/batch_decoder.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  xgdrl::proto::SampleBatch batch;
  if (!batch.ParseFromArray(data, static_cast<int>(size))) return 0;
  xgdrl::learner::BatchDecoder decoder(
      xgdrl::StateSpec{/*frame_stack=*/2, /*frame_size=*/16,
                       /*num_actions=*/12},
      nullptr, 64);
  xgdrl::learner::DecodedBatch out;
  (void)decoder.Decode(batch, &out);
  return 0;
}
