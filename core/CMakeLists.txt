# core: shared vocabulary (DESIGN.md §3). Links no project library.
file(GLOB core_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
add_library(hullcast_core STATIC ${core_sources})
target_link_libraries(hullcast_core
  PUBLIC Eigen3::Eigen spdlog::spdlog yaml-cpp protobuf::libprotobuf PkgConfig::ZMQ
         opencv_core opencv_imgproc opencv_imgcodecs opencv_calib3d Threads::Threads)
target_include_directories(hullcast_core PUBLIC ${PROJECT_SOURCE_DIR})
target_include_directories(hullcast_core SYSTEM PUBLIC ${OpenCV_INCLUDE_DIRS})
