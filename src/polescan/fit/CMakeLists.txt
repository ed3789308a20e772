# The body template and the fitting of it to scans.
polescan_add_module(NAME fit
  SOURCES body_template.cc template_builder.cc
  DEPS polescan::measure polescan::body polescan::mesh polescan::util nlohmann_json::nlohmann_json)

polescan_add_test(MODULE fit NAME body_template SOURCES body_template_test.cc DEPS polescan::fit)
