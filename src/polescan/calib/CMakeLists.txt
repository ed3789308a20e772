# Calibration: intrinsics from board captures, the rig from the cylinder target, COLMAP export.
polescan_add_module(NAME calib
  SOURCES board_calibration.cc calib_options_json.cc
          calibration_file.cc
          chart.cc
          colmap_model.cc
          cylinder_target.cc
          pose_parameters.cc
          rig_calibration.cc
          rigid_fit.cc
          surface_point.cc
          target_corners.cc
          texture_grey.cc
  DEPS polescan::bundle polescan::rig polescan::geometry polescan::util Ceres::ceres
  PRIVATE_DEPS opencv_core opencv_imgproc opencv_calib3d opencv_aruco fmt::fmt)

polescan_add_tests(MODULE calib DEPS polescan::calib NAMES
  colmap_model cost_functors rigid_fit cylinder_target surface_point calibration_file)
polescan_add_test(MODULE calib NAME options_json SOURCES calib_options_json_test.cc DEPS polescan::calib)
