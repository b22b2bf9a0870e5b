find_package(Protobuf REQUIRED)
protobuf_generate_cpp(MCSWEEP_PROTO_SRCS MCSWEEP_PROTO_HDRS mcsweep.proto)
add_library(mcsweep_proto ${MCSWEEP_PROTO_SRCS} ${MCSWEEP_PROTO_HDRS})
add_library(mcsweep::proto ALIAS mcsweep_proto)
# Generated code is not ours to hold to -Werror; consumers include it as "proto/mcsweep.pb.h".
target_include_directories(mcsweep_proto PUBLIC ${PROJECT_BINARY_DIR})
target_link_libraries(mcsweep_proto PUBLIC protobuf::libprotobuf)
