# Real captures (image folders, OpenCV procam calibrations) as capture bundles.
polescan_add_module(NAME import
  SOURCES image_folder.cc import.cc import_options_json.cc import_sequence.cc procam_calibration.cc
  DEPS polescan::bundle polescan::rig polescan::geometry polescan::util TBB::tbb
  PRIVATE_DEPS OpenImageIO::OpenImageIO opencv_core)

polescan_add_test(MODULE import NAME image_folder SOURCES image_folder_test.cc
                  DEPS polescan::import OpenImageIO::OpenImageIO)
polescan_add_tests(MODULE import DEPS polescan::import NAMES procam_calibration import_sequence)
polescan_add_test(MODULE import NAME import SOURCES import_test.cc DEPS polescan::import OpenImageIO::OpenImageIO)
polescan_add_test(MODULE import NAME options_json SOURCES import_options_json_test.cc DEPS polescan::import)
