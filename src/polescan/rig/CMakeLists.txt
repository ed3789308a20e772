polescan_add_module(NAME rig
  SOURCES calibration.cc rig.cc sequence.cc
  DEPS polescan::geometry polescan::util)

polescan_add_test(MODULE rig NAME sequence SOURCES sequence_test.cc DEPS polescan::rig)
polescan_add_test(MODULE rig NAME rig SOURCES rig_test.cc DEPS polescan::rig)
