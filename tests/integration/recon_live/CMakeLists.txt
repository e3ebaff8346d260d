# Acceptance 4 of issue 4: the live recon pipeline (assembler -> 2 workers ->
# sequencer) on loopback with simulated views.
if(TARGET hullcast_simulator AND TARGET hullcast_recon)
  hullcast_add_test(NAME integration_recon_live SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/recon_live_test.cc
                    LIBS hullcast_recon hullcast_simulator hullcast_proto hullcast_core
                    LABEL integration TIMEOUT 300)
endif()
# The same pipeline as three `hullcast recon --role ...` processes.
if(TARGET hullcast_simulator AND TARGET hullcast_recon)
  hullcast_add_test(NAME integration_recon_cli SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/recon_cli_test.cc
                    LIBS hullcast_recon hullcast_simulator hullcast_proto hullcast_core
                    LABEL integration TIMEOUT 300)
  add_dependencies(integration_recon_cli hullcast)
endif()
