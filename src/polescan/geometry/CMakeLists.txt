polescan_add_module(NAME geometry
  SOURCES camera_model.cc rigid3.cc triangulation.cc
  DEPS polescan::util Eigen3::Eigen nlohmann_json::nlohmann_json)

polescan_add_test(MODULE geometry NAME camera_model SOURCES camera_model_test.cc DEPS polescan::geometry)
polescan_add_test(MODULE geometry NAME rigid3 SOURCES rigid3_test.cc DEPS polescan::geometry)
polescan_add_test(MODULE geometry NAME triangulation SOURCES triangulation_test.cc DEPS polescan::geometry)
