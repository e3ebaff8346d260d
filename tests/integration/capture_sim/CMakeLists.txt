# Capture daemon against the simulator's GigE Vision cameras (issue 5, acceptance
# 1–3), through Aravis on loopback. SERIAL: the cameras bind fixed loopback
# addresses (127.0.0.12…, .20…, .30…) and the fixed GVCP port.
hullcast_add_test(NAME capture_sim_test SOURCES capture_sim_test.cc
                  LIBS hullcast_capture hullcast_simulator hullcast_proto PkgConfig::ARAVIS LABEL integration
                  TIMEOUT 200 SERIAL)
