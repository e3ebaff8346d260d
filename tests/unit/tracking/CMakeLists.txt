# Unit tests of the tracking stage (convex segmentation by visibility, §2).
add_library(hullcast_tracking_test_shapes STATIC test_shapes.cc)
target_link_libraries(hullcast_tracking_test_shapes PUBLIC hullcast_core Eigen3::Eigen)
target_include_directories(hullcast_tracking_test_shapes PUBLIC ${PROJECT_SOURCE_DIR})

file(GLOB tracking_tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cc)
list(FILTER tracking_tests EXCLUDE REGEX "epvh_hull_test\\.cc$")
foreach(src ${tracking_tests})
  get_filename_component(name ${src} NAME_WE)
  hullcast_add_test(NAME tracking_${name} SOURCES ${src}
                    LIBS hullcast_tracking hullcast_tracking_test_shapes LABEL unit)
endforeach()

# Segmentation of EPVH hulls of the simulator's actors: needs the simulator and
# recon libraries (tests may link any stage).
if(TARGET hullcast_simulator AND TARGET hullcast_recon)
  hullcast_add_test(NAME tracking_epvh_hull_test SOURCES epvh_hull_test.cc
                    LIBS hullcast_tracking hullcast_simulator hullcast_recon LABEL integration TIMEOUT 600)
endif()
