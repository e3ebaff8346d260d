# simulator: the synthetic studio (issue 3). Links core and proto only (DESIGN.md §3).
file(GLOB simulator_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
add_library(hullcast_simulator STATIC ${simulator_sources})
set(simulator_libs hullcast_core embree TBB::tbb opencv_core opencv_imgproc opencv_imgcodecs PkgConfig::ARAVIS)
if(TARGET hullcast_proto)
  list(APPEND simulator_libs hullcast_proto)
endif()
target_link_libraries(hullcast_simulator PUBLIC ${simulator_libs})

# The renderer's per-pixel exposure + noise (render_expose.h) has an AVX-512 build
# beside the baseline (x86-64-v2) one, picked at run time. No fused multiply-add
# in it: the images stay bit-identical to the portable build.
if(CMAKE_SYSTEM_PROCESSOR MATCHES "x86_64|AMD64")
  file(GLOB simulator_avx512_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_avx512.cc)
  set_source_files_properties(${simulator_avx512_sources} PROPERTIES COMPILE_OPTIONS
    "-mavx512f;-mavx512dq;-mavx512bw;-mavx512vl;-mavx512vbmi;-ffp-contract=off")
endif()
