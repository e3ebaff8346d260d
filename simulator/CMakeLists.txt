# simulator: the synthetic studio (issue 3). Links core and proto only (DESIGN.md §3).
file(GLOB simulator_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
add_library(hullcast_simulator STATIC ${simulator_sources})
set(simulator_libs hullcast_core embree TBB::tbb opencv_core opencv_imgproc opencv_imgcodecs PkgConfig::ARAVIS)
if(TARGET hullcast_proto)
  list(APPEND simulator_libs hullcast_proto)
endif()
target_link_libraries(hullcast_simulator PUBLIC ${simulator_libs})
