# Background subtraction benchmark (issue 5): ours beside OpenCV MOG2 and KNN.
# Run: build-*/tests/bench/background/background_bench [--frames N] [--sim]
if(TARGET hullcast_simulator)
  hullcast_add_bench(NAME background_bench SOURCES background_bench.cc
                     LIBS hullcast_capture hullcast_simulator opencv_video)
endif()
