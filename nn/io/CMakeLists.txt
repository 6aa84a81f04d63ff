# xgdrl_nn_proto: nn <-> proto/nn.proto conversion and weight files. The only
# nn code that links protobuf. The learner checkpoint container is here too,
# so that readers of a checkpoint need no trainer.
xgdrl_add_library(xgdrl_nn_proto
  SOURCES proto_convert.cc weights_file.cc learner_checkpoint_file.cc
  DEPS xgdrl_nn xgdrl_proto xgdrl_common)
target_compile_options(xgdrl_nn_proto PRIVATE $<$<CXX_COMPILER_ID:GNU>:-Wno-maybe-uninitialized>)
