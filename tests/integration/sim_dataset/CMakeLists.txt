# Acceptance 1 of issue 3: `hullcast sim --out DIR --frames 60` (default room) and
# its ground truth checked with an independent rasteriser.
hullcast_add_test(NAME sim_dataset_test SOURCES dataset_test.cc LIBS hullcast_simulator LABEL integration TIMEOUT 600)
add_dependencies(sim_dataset_test hullcast)
