# tracking: convex segmentation by visibility (§2), coherent segments (§3), ...
# Links core (and proto) only: never another stage library (DESIGN.md §3).
file(GLOB tracking_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
add_library(hullcast_tracking STATIC ${tracking_sources})
target_link_libraries(hullcast_tracking
  PUBLIC hullcast_core hullcast_proto Eigen3::Eigen
  PRIVATE embree nanoflann::nanoflann TBB::tbb)
target_include_directories(hullcast_tracking PUBLIC ${PROJECT_SOURCE_DIR})
