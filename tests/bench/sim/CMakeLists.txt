hullcast_add_bench(NAME bench_sim SOURCES sim_bench.cc LIBS hullcast_simulator)
