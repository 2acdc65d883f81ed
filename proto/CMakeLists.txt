# The protocol: generated C++ for proto/granair/v1/*.proto, and nothing else.
set(GRANAIR_PROTOS
    ${CMAKE_CURRENT_SOURCE_DIR}/granair/v1/envelope.proto
    ${CMAKE_CURRENT_SOURCE_DIR}/granair/v1/scene.proto
    ${CMAKE_CURRENT_SOURCE_DIR}/granair/v1/session.proto
    ${CMAKE_CURRENT_SOURCE_DIR}/granair/v1/exchange.proto)
set(gen_dir ${CMAKE_CURRENT_BINARY_DIR}/gen)
file(MAKE_DIRECTORY ${gen_dir})
set(gen_srcs "")
set(gen_hdrs "")
foreach(p ${GRANAIR_PROTOS})
  get_filename_component(stem ${p} NAME_WE)
  list(APPEND gen_srcs ${gen_dir}/granair/v1/${stem}.pb.cc)
  list(APPEND gen_hdrs ${gen_dir}/granair/v1/${stem}.pb.h)
endforeach()
add_custom_command(
  OUTPUT ${gen_srcs} ${gen_hdrs}
  COMMAND protobuf::protoc --cpp_out=${gen_dir} -I ${CMAKE_CURRENT_SOURCE_DIR} ${GRANAIR_PROTOS}
  DEPENDS ${GRANAIR_PROTOS} protobuf::protoc
  COMMENT "protoc: granair/v1/*.proto"
  VERBATIM)
add_library(granair_proto STATIC ${gen_srcs})
target_include_directories(granair_proto SYSTEM PUBLIC ${gen_dir})
target_link_libraries(granair_proto PUBLIC protobuf::libprotobuf)
