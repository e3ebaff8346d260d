# Issue 4, acceptance 2: EPVH against the simulator's ground truth on 100
# frames (handshake, enter_exit, juggle), through mask → contours → EPVH, with
# 256³ voxel carving (tests/unit/recon/voxel_carving.h) as the volume check.
# hullcast_recon_test_support is defined later (tests/unit/recon); CMake
# resolves link targets at generate time.
if(TARGET hullcast_simulator AND TARGET hullcast_recon)
  hullcast_add_test(NAME integration_recon_truth SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/recon_truth_test.cc
                    LIBS hullcast_recon_test_support hullcast_recon hullcast_simulator hullcast_core
                    LABEL integration TIMEOUT 600)
endif()
