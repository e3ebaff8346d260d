# End-to-end: the whole room as separate processes (`hullcast studio`).
hullcast_add_test(NAME e2e_studio_test SOURCES studio_e2e_test.cc
                  LIBS hullcast_proto hullcast_core LABEL e2e TIMEOUT 400 SERIAL)
add_dependencies(e2e_studio_test hullcast)
