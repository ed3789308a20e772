polescan_add_module(NAME body
  SOURCES ansur2_statistics.cc body_generator.cc body_landmarks.cc body_options_json.cc body_parameters.cc body_shape.cc
          implicit_shapes.cc
  DEPS polescan::measure polescan::mesh polescan::geometry polescan::util TBB::tbb)

polescan_add_tests(MODULE body DEPS polescan::body NAMES implicit_shapes body_parameters body_generator)
polescan_add_test(MODULE body NAME options_json SOURCES body_options_json_test.cc DEPS polescan::body)
