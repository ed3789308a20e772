# The body template and the fitting of it to scans.
polescan_add_module(NAME fit
  SOURCES body_template.cc fit_landmarks.cc fit_measurements.cc fit_model.cc fit_options_json.cc fit_truth.cc scan_frame.cc template_builder.cc
  DEPS polescan::measure polescan::body polescan::mesh polescan::util nlohmann_json::nlohmann_json
  PRIVATE_DEPS TBB::tbb fmt::fmt)

polescan_add_test(MODULE fit NAME body_template SOURCES body_template_test.cc DEPS polescan::fit)
polescan_add_test(MODULE fit NAME options_json SOURCES fit_options_json_test.cc DEPS polescan::fit)
polescan_add_test(MODULE fit NAME fit_landmarks SOURCES fit_landmarks_test.cc DEPS polescan::fit)
polescan_add_test(MODULE fit NAME fit_measurements SOURCES fit_measurements_test.cc DEPS polescan::fit)
