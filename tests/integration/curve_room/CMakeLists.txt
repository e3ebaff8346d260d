# A daemon of a CURVE-keyed room (`hullcast track`) talks CURVE on every link
# (app/room.h, core/transport.h InstallProcessCurve), as on several hosts.
hullcast_add_test(NAME integration_curve_room SOURCES curve_room_test.cc
                  LIBS hullcast_core hullcast_proto hullcast_tracking_test_shapes LABEL integration TIMEOUT 180)
add_dependencies(integration_curve_room hullcast)
