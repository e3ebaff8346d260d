# EPVH on simulated frames, 16 cameras at 1280×1024, one actor (issue 4,
# acceptance 5, second bullet), beside 256³ voxel carving in the same process.
# Run: build-*/tests/bench/epvh_sim/epvh_sim_bench [frames] [repeats] [motion] [cameras width height]
if(TARGET hullcast_simulator AND TARGET hullcast_recon)
  hullcast_add_bench(NAME epvh_sim_bench SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/epvh_sim_bench.cc
                     LIBS hullcast_recon_test_support hullcast_recon hullcast_simulator hullcast_core)
endif()
