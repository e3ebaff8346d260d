# Unit tests of the server library (issue 6): WebSocket frame encoding,
# bounded client queues, metrics text, monitor statistics, gateway HTTP routes.
file(GLOB server_tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cc)
foreach(src ${server_tests})
  get_filename_component(name ${src} NAME_WE)
  hullcast_add_test(NAME server_${name} SOURCES ${src} LIBS hullcast_server LABEL unit TIMEOUT 120)
endforeach()
