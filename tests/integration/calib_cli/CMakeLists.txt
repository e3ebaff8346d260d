# `hullcast calib` run as a process (issue 2): needs the built executable.
hullcast_add_test(NAME integration_calib_cli SOURCES calib_cli_test.cc LIBS hullcast_core LABEL integration TIMEOUT 120)
add_dependencies(integration_calib_cli hullcast)
