# Every .proto here is compiled into one library, xgdrl_proto: the only
# language shared between processes. Generated headers land in
# ${PROJECT_BINARY_DIR}/proto, included as "proto/wire.pb.h"; imports between
# protos name the file only (import "nn.proto").
file(GLOB XGDRL_PROTOS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.proto)
if(XGDRL_PROTOS)
  add_library(xgdrl_proto STATIC ${XGDRL_PROTOS})
  target_link_libraries(xgdrl_proto PUBLIC protobuf::libprotobuf)
  target_include_directories(xgdrl_proto PUBLIC ${PROJECT_BINARY_DIR})
  protobuf_generate(TARGET xgdrl_proto
    IMPORT_DIRS ${PROJECT_SOURCE_DIR}
    PROTOC_OUT_DIR ${PROJECT_BINARY_DIR}/proto)
endif()
