polescan_add_module(NAME measure
  SOURCES body_measurements.cc landmarks.cc slice.cc
  DEPS polescan::mesh polescan::geometry polescan::util)

polescan_add_test(MODULE measure NAME slice SOURCES slice_test.cc DEPS polescan::measure)
polescan_add_test(MODULE measure NAME body_measurements SOURCES body_measurements_test.cc DEPS polescan::measure)
