# recon: EPVH visual hulls, contours from masks, mesh finishing (DESIGN.md §3).
# Links core and proto only; never another stage library.
# libjpeg-turbo (libjpeg62-turbo-dev) for the colour pass's scaled, cropped
# JPEG decodes (recon/finishing.cc): cv::imdecode scales (IMREAD_REDUCED_*) but
# cannot skip rows or crop columns.
find_package(JPEG REQUIRED)
file(GLOB recon_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
add_library(hullcast_recon STATIC ${recon_sources})
target_link_libraries(hullcast_recon
  PUBLIC hullcast_core opencv_core opencv_imgproc opencv_imgcodecs TBB::tbb embree draco::draco JPEG::JPEG)
if(TARGET hullcast_proto)
  target_link_libraries(hullcast_recon PUBLIC hullcast_proto)
endif()
target_include_directories(hullcast_recon PUBLIC ${PROJECT_SOURCE_DIR})
