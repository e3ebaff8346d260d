# Camera model benchmark (issue 2): our Newton undistortion beside
# cv::undistortPoints, in the same process.
# Run: build-*/tests/bench/camera/camera_bench [--points N]
hullcast_add_bench(NAME camera_bench SOURCES camera_bench.cc LIBS hullcast_core opencv_calib3d)
