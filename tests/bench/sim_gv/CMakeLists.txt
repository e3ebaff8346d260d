# Served GigE Vision frame rate of the simulated room beside the renderer alone.
hullcast_add_bench(NAME sim_gv_serve_bench SOURCES gv_serve_bench.cc LIBS hullcast_simulator PkgConfig::ARAVIS)
target_compile_definitions(sim_gv_serve_bench PRIVATE HULLCAST_BINARY_DIR="${PROJECT_BINARY_DIR}")
# The simulated cameras paced like the capture daemon drives them (25 fps on the
# room clock): trigger → receive latency and per-thread CPU.
hullcast_add_bench(NAME sim_gv_paced_bench SOURCES gv_paced_bench.cc LIBS hullcast_simulator PkgConfig::ARAVIS)
target_compile_definitions(sim_gv_paced_bench PRIVATE HULLCAST_BINARY_DIR="${PROJECT_BINARY_DIR}")
