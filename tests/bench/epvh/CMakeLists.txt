# EPVH benchmark beside 256³ voxel carving in the same process (issue 4,
# acceptance 5). Run: build-*/tests/bench/epvh/epvh_bench [repeats] [synthetic image size]
hullcast_add_bench(NAME epvh_bench SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/epvh_bench.cc
                   LIBS hullcast_recon_test_support)
# Closed/manifold report over simulated frames (needs the simulator library).
# Run: build-*/tests/bench/epvh/epvh_frames [motion] [cameras] [frames] [width height]
if(TARGET hullcast_simulator)
  hullcast_add_bench(NAME epvh_frames SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/epvh_frames.cc
                     LIBS hullcast_recon hullcast_simulator hullcast_core)
endif()
