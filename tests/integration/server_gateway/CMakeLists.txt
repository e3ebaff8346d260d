# Gateway fan-out under load (issue 6, acceptance 4): 25 fps synthetic mesh
# frames → gateway → a native ZeroMQ client + 20 WebSocket clients, then the
# same with one stalled client.
hullcast_add_test(NAME integration_server_gateway SOURCES gateway_fanout_test.cc
                  LIBS hullcast_server LABEL integration TIMEOUT 180 SERIAL)
