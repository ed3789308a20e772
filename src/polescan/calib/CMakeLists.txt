# Calibration: intrinsics from board captures (and, to come, the rig from the cylinder).
polescan_add_module(NAME calib
  SOURCES board_calibration.cc colmap_model.cc
  DEPS polescan::bundle polescan::geometry polescan::util
  PRIVATE_DEPS opencv_core opencv_imgproc opencv_calib3d)

polescan_add_test(MODULE calib NAME colmap_model SOURCES colmap_model_test.cc DEPS polescan::calib)
