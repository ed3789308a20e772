polescan_add_module(NAME geometry
  SOURCES camera_model.cc rigid3.cc triangulation.cc
  DEPS polescan::util Eigen3::Eigen nlohmann_json::nlohmann_json)

polescan_add_tests(MODULE geometry DEPS polescan::geometry NAMES camera_model rigid3 triangulation)
