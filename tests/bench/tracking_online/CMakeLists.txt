# Online ε-cover update per frame beside the per-frame baseline (issue 7,
# acceptance 5); EPVH hulls of the simulator when those libraries exist.
hullcast_add_bench(NAME tracking_online_bench SOURCES online_bench.cc
                   LIBS hullcast_tracking hullcast_tracking_test_shapes)
if(TARGET hullcast_simulator AND TARGET hullcast_recon)
  target_link_libraries(tracking_online_bench PRIVATE hullcast_simulator hullcast_recon)
  target_compile_definitions(tracking_online_bench PRIVATE HULLCAST_BENCH_EPVH)
endif()
