# Unit tests of capture/ (issue 5): background model, silhouettes, demosaicing, JPEG.
foreach(name background_model_test silhouette_test demosaic_test jpeg_test)
  hullcast_add_test(NAME ${name} SOURCES ${name}.cc LIBS hullcast_capture LABEL unit)
endforeach()
# Camera backends and synchronization (issue 5, without hardware).
foreach(name sync_ids_test exposure_slots_test v4l2_formats_test hotplug_usb_test)
  hullcast_add_test(NAME capture_${name} SOURCES ${name}.cc LIBS hullcast_capture LABEL unit)
endforeach()
