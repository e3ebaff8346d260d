# `hullcast serve` and `hullcast monitor` run as processes (issue 6).
hullcast_add_test(NAME integration_server_cli SOURCES server_cli_test.cc
                  LIBS hullcast_server LABEL integration TIMEOUT 120)
add_dependencies(integration_server_cli hullcast)
target_compile_definitions(integration_server_cli PRIVATE HULLCAST_EXE="$<TARGET_FILE:hullcast>")
