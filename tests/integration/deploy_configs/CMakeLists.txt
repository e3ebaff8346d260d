# The shipped deploy/configs (issue 6): each one loads, every daemon's options
# parse from it on every host, and the multi-host room's keys and endpoints fit
# together. Also runs `hullcast keys`.
hullcast_add_test(NAME integration_deploy_configs SOURCES deploy_configs_test.cc
                  LIBS hullcast_core hullcast_capture hullcast_recon hullcast_tracking hullcast_server
                  LABEL integration TIMEOUT 120)
add_dependencies(integration_deploy_configs hullcast)
