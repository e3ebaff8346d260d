# capture: camera backends, synchronization, background model, silhouettes, daemon
# (DESIGN.md §3). Links core (and proto) only, never another stage library.
file(GLOB capture_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
add_library(hullcast_capture STATIC ${capture_sources})
target_link_libraries(hullcast_capture
  PUBLIC hullcast_core opencv_core opencv_imgproc opencv_imgcodecs)
target_include_directories(hullcast_capture PUBLIC ${PROJECT_SOURCE_DIR})

# Hot per-pixel kernels get an AVX2+FMA build beside the baseline (x86-64-v2) one;
# the caller picks at run time with __builtin_cpu_supports, so the binary still
# runs on CPUs without AVX2. Files named *_avx2.cc are the AVX2 builds.
if(CMAKE_SYSTEM_PROCESSOR MATCHES "x86_64|AMD64")
  file(GLOB capture_avx2_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_avx2.cc)
  set_source_files_properties(${capture_avx2_sources} PROPERTIES COMPILE_OPTIONS "-mavx2;-mfma;-mbmi;-mbmi2;-mlzcnt")
endif()

# Camera backends and the daemon (capture_daemon.cc, aravis_camera.cc,
# v4l2_camera.cc, usb_hotplug.cc): Aravis, V4L2, libusb, and proto for the
# SilhouetteFrame/Health messages (proto → core only, so no stage cycle).
target_link_libraries(hullcast_capture PUBLIC hullcast_proto PkgConfig::ARAVIS PkgConfig::V4L2 PkgConfig::LIBUSB PkgConfig::ZMQ)
