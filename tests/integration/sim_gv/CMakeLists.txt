# Hardware in the loop (issue 3): simulated cameras served as GigE Vision devices
# on loopback addresses, received through Aravis. SERIAL: they bind fixed
# addresses (127.0.0.50…, 127.0.0.60…) and the fixed GVCP port, so two of them
# (or another test serving cameras) must not run at the same time.
hullcast_add_test(NAME sim_gv_serve_test SOURCES gv_serve_test.cc
                  LIBS hullcast_simulator PkgConfig::ARAVIS LABEL integration TIMEOUT 180 SERIAL)
hullcast_add_test(NAME sim_gv_studio_test SOURCES gv_studio_test.cc
                  LIBS hullcast_simulator PkgConfig::ARAVIS LABEL integration TIMEOUT 240 SERIAL)
