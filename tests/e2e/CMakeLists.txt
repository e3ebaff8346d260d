# End-to-end: the whole room as separate processes (`hullcast studio`).
# SERIAL: each room serves its cameras on fixed loopback addresses and the
# fixed GVCP port (studio: 127.0.0.30-37, ports 17100+; restart: 127.0.0.20-27,
# ports 17300+).
hullcast_add_test(NAME e2e_studio_test SOURCES studio_e2e_test.cc
                  LIBS hullcast_proto hullcast_core LABEL e2e TIMEOUT 400 SERIAL)
add_dependencies(e2e_studio_test hullcast)
hullcast_add_test(NAME e2e_studio_restart_test SOURCES studio_restart_e2e_test.cc
                  LIBS hullcast_proto hullcast_core LABEL e2e TIMEOUT 600 SERIAL)
add_dependencies(e2e_studio_restart_test hullcast)
