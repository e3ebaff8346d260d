# Unit tests of the simulator: one executable per *_test.cc (simulator_<name>).
file(GLOB simulator_tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cc)
foreach(src ${simulator_tests})
  get_filename_component(name ${src} NAME_WE)
  hullcast_add_test(NAME simulator_${name} SOURCES ${src} LIBS hullcast_simulator LABEL unit)
endforeach()
