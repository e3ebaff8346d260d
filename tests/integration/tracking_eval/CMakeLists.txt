# Issue 7 acceptance 1 and 2: the online ε-cover on the simulator's dance,
# handshake, juggle and enter_exit through EPVH hulls, beside the per-frame
# baseline. Links the simulator and recon (tests may link any stage).
if(TARGET hullcast_simulator AND TARGET hullcast_recon)
  hullcast_add_test(NAME integration_tracking_eval SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/tracking_eval_test.cc
                    LIBS hullcast_tracking hullcast_simulator hullcast_recon hullcast_core
                    LABEL integration TIMEOUT 600)
endif()
