polescan_add_module(NAME rig
  SOURCES calibration.cc rig.cc sequence.cc
  DEPS polescan::geometry polescan::util)

polescan_add_tests(MODULE rig DEPS polescan::rig NAMES sequence rig)
