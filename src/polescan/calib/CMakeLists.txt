# Calibration: intrinsics from board captures (and, to come, the rig from the cylinder).
polescan_add_module(NAME calib
  SOURCES board_calibration.cc
  DEPS polescan::bundle polescan::geometry polescan::util
  PRIVATE_DEPS opencv_core opencv_imgproc opencv_calib3d)
