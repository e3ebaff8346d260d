# server: client gateway (ZeroMQ re-publishing, HTTP + WebSocket for the
# browser viewer in web/), metrics, stream statistics (DESIGN.md §3).
# Depends on core and proto only.
file(GLOB server_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
add_library(hullcast_server STATIC ${server_sources})
target_link_libraries(hullcast_server PUBLIC hullcast_core hullcast_proto Boost::headers Threads::Threads)
# Where the viewer lives in the source tree (default web root of the gateway).
target_compile_definitions(hullcast_server PRIVATE HULLCAST_WEB_DIR="${CMAKE_CURRENT_SOURCE_DIR}/web")
# Recording chunk checksums (server/recording_format.cc): zlib's crc32.
find_package(ZLIB REQUIRED)
target_link_libraries(hullcast_server PRIVATE ZLIB::ZLIB)
