hullcast_add_bench(NAME bench_sim SOURCES sim_bench.cc LIBS hullcast_simulator)
# One instant of the 320x240 room on one thread, split by stage (pose, build, views).
hullcast_add_bench(NAME bench_sim_view SOURCES sim_view_bench.cc LIBS hullcast_simulator)
