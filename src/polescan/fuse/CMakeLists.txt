# Fusion: range images into one world-frame, single-layer, oriented cloud.
polescan_add_module(NAME fuse
  SOURCES cloud_truth.cc fuse.cc fuse_options_json.cc sway.cc
  DEPS polescan::range polescan::bundle polescan::rig polescan::mesh polescan::body polescan::geometry polescan::util
  PRIVATE_DEPS fmt::fmt OpenMP::OpenMP_CXX)
polescan_add_test(MODULE fuse NAME sway SOURCES sway_test.cc DEPS polescan::fuse)
polescan_add_test(MODULE fuse NAME options_json SOURCES fuse_options_json_test.cc DEPS polescan::fuse)
