# Static convex segmentation of ~5,000-vertex hulls (analytic and, when the
# simulator and recon libraries exist, real EPVH hulls) beside a normal-based
# region-growing baseline, in the same process.
set(tracking_bench_libs hullcast_tracking hullcast_tracking_test_shapes)
if(TARGET hullcast_simulator AND TARGET hullcast_recon)
  list(APPEND tracking_bench_libs hullcast_simulator hullcast_recon)
endif()
hullcast_add_bench(NAME tracking_segmentation_bench SOURCES segmentation_bench.cc LIBS ${tracking_bench_libs})
if(TARGET hullcast_simulator AND TARGET hullcast_recon)
  target_compile_definitions(tracking_segmentation_bench PRIVATE HULLCAST_BENCH_EPVH)
endif()
