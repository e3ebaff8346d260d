# proto: wire schemas (hullcast.proto, package hullcast.v1), the generated
# library and conversions to core types (DESIGN.md §3). Depends on core only.
file(GLOB proto_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
file(GLOB proto_schemas CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.proto)
add_library(hullcast_proto STATIC ${proto_sources} ${proto_schemas})

# Generated code goes to <build>/proto/gen/proto/*.pb.{h,cc}, so it is included
# as "proto/hullcast.pb.h" like a source header.
set(proto_gen_root ${CMAKE_CURRENT_BINARY_DIR}/gen)
file(MAKE_DIRECTORY ${proto_gen_root}/proto)
protobuf_generate(TARGET hullcast_proto LANGUAGE cpp
                  PROTOC_OUT_DIR ${proto_gen_root}/proto)
# Generated sources are not ours to keep warning-free.
get_target_property(proto_all_sources hullcast_proto SOURCES)
foreach(src ${proto_all_sources})
  if(src MATCHES "\\.pb\\.cc$")
    set_source_files_properties(${src} PROPERTIES COMPILE_OPTIONS "-w")
  endif()
endforeach()

target_link_libraries(hullcast_proto PUBLIC hullcast_core protobuf::libprotobuf PRIVATE draco::draco)
# SYSTEM: warnings from generated headers do not reach our code.
target_include_directories(hullcast_proto SYSTEM PUBLIC ${proto_gen_root})
