# Unit tests of the simulator: one executable per *_test.cc (simulator_<name>).
file(GLOB simulator_tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cc)
foreach(src ${simulator_tests})
  get_filename_component(name ${src} NAME_WE)
  # gv_device_test's cases all bind 127.0.0.59:3956: run one at a time (with
  # ctest -j2 two of them collided, "Address already in use").
  set(serial)
  if(name STREQUAL "gv_device_test")
    set(serial SERIAL)
  endif()
  hullcast_add_test(NAME simulator_${name} SOURCES ${src} LIBS hullcast_simulator LABEL unit ${serial})
endforeach()
