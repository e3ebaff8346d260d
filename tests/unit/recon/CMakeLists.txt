# Recon tests. recon_test_support and voxel_carving are test-only helpers (the
# voxel-carving baseline must not live in recon/), shared with tests/bench/epvh.
add_library(hullcast_recon_test_support STATIC
  ${CMAKE_CURRENT_SOURCE_DIR}/recon_test_support.cc
  ${CMAKE_CURRENT_SOURCE_DIR}/voxel_carving.cc
  ${CMAKE_CURRENT_SOURCE_DIR}/synthetic_scenes.cc)
target_link_libraries(hullcast_recon_test_support PUBLIC hullcast_recon hullcast_core opencv_imgcodecs TBB::tbb)

foreach(name contours predicates triangulate epvh finishing view_cone)
  hullcast_add_test(NAME recon_${name}_test SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/${name}_test.cc
                    LIBS hullcast_recon_test_support LABEL unit)
endforeach()
hullcast_add_test(NAME recon_epvh_dino_test SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/epvh_dino_test.cc
                  LIBS hullcast_recon_test_support LABEL unit)
hullcast_add_test(NAME recon_epvh_stress_test SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/epvh_stress_test.cc
                  LIBS hullcast_recon_test_support LABEL unit TIMEOUT 600)
# Live roles (assembler, worker, sequencer): logic without sockets.
foreach(name assembler assembler_dispatch sequencer sequencer_daemon worker recon_daemon)
  hullcast_add_test(NAME recon_${name}_test SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/${name}_test.cc
                    LIBS hullcast_recon_test_support hullcast_proto LABEL unit)
endforeach()
