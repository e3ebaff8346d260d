# Trigger-to-browser latency of the whole room (issue 6, acceptance 7): spawns
# `hullcast studio` on its own ports (18100+) and loopback addresses
# (127.0.0.40-47), reads it like a browser (WebSocket) and a native client
# (ZeroMQ), prints the per-stage breakdown. Run:
#   build/tests/bench/latency/latency_bench [--frames 500] [--source replay]  (replay: recon + server half only)
# worker_bench: CPU per frame of one recon worker on the same room's views
# (EPVH + colour, beside EPVH alone). Run: build/tests/bench/latency/worker_bench
add_library(hullcast_latency_bench_support STATIC replay_views.cc)
target_link_libraries(hullcast_latency_bench_support PUBLIC hullcast_simulator hullcast_capture hullcast_proto hullcast_core)
hullcast_add_bench(NAME latency_bench SOURCES latency_bench.cc
                  LIBS hullcast_latency_bench_support hullcast_server hullcast_simulator hullcast_capture hullcast_proto hullcast_core)
target_compile_definitions(latency_bench PRIVATE HULLCAST_BINARY_DIR="${PROJECT_BINARY_DIR}")
add_dependencies(latency_bench hullcast)
hullcast_add_bench(NAME worker_bench SOURCES worker_bench.cc
                  LIBS hullcast_latency_bench_support hullcast_recon hullcast_proto hullcast_core)
