polescan_add_module(NAME measure
  SOURCES body_measurements.cc iso20685.cc landmarks.cc landmarks_json.cc sex.cc slice.cc
  DEPS polescan::mesh polescan::geometry polescan::util)

polescan_add_tests(MODULE measure DEPS polescan::measure NAMES slice body_measurements iso20685)
