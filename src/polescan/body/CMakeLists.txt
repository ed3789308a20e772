polescan_add_module(NAME body
  SOURCES ansur2_statistics.cc body_generator.cc body_landmarks.cc body_options_json.cc body_parameters.cc body_shape.cc
          implicit_shapes.cc
  DEPS polescan::measure polescan::mesh polescan::geometry polescan::util TBB::tbb)

polescan_add_test(MODULE body NAME implicit_shapes SOURCES implicit_shapes_test.cc DEPS polescan::body)
polescan_add_test(MODULE body NAME body_parameters SOURCES body_parameters_test.cc DEPS polescan::body)
polescan_add_test(MODULE body NAME body_generator SOURCES body_generator_test.cc DEPS polescan::body)
polescan_add_test(MODULE body NAME options_json SOURCES body_options_json_test.cc DEPS polescan::body)
