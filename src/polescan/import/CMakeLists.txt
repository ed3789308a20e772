# Real captures (image folders, OpenCV procam calibrations) as capture bundles.
polescan_add_module(NAME import
  SOURCES image_folder.cc import.cc import_options_json.cc import_sequence.cc procam_calibration.cc
  DEPS polescan::bundle polescan::rig polescan::geometry polescan::util TBB::tbb
  PRIVATE_DEPS OpenImageIO::OpenImageIO opencv_core)

polescan_add_test(MODULE import NAME image_folder SOURCES image_folder_test.cc
                  DEPS polescan::import OpenImageIO::OpenImageIO)
polescan_add_test(MODULE import NAME procam_calibration SOURCES procam_calibration_test.cc DEPS polescan::import)
polescan_add_test(MODULE import NAME import_sequence SOURCES import_sequence_test.cc DEPS polescan::import)
polescan_add_test(MODULE import NAME import SOURCES import_test.cc DEPS polescan::import OpenImageIO::OpenImageIO)
polescan_add_test(MODULE import NAME options_json SOURCES import_options_json_test.cc DEPS polescan::import)
