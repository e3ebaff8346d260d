# Gateway bench (issue 6): publish → WebSocket client latency and bytes per
# mesh frame, raw and Draco beside the JSON baseline. Run:
#   build/tests/bench/server/server_gateway_bench
hullcast_add_bench(NAME server_gateway_bench SOURCES gateway_bench.cc LIBS hullcast_server)
target_compile_definitions(server_gateway_bench PRIVATE HULLCAST_BINARY_DIR="${PROJECT_BINARY_DIR}")
