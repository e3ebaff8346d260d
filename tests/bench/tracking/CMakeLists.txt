# Static convex segmentation of a ~5,000-vertex hull beside a normal-based
# region-growing baseline, in the same process.
hullcast_add_bench(NAME tracking_segmentation_bench SOURCES segmentation_bench.cc
                   LIBS hullcast_tracking hullcast_tracking_test_shapes)
