# Surfaces from oriented clouds: screened Poisson reconstruction, trimming, accuracy against a true surface.
polescan_add_module(NAME surface
  SOURCES mesh_accuracy.cc poisson.cc surface_options_json.cc sample_cloud.cc spatial_grid.cc
  DEPS polescan::body polescan::mesh polescan::util
  PRIVATE_DEPS TBB::tbb)

polescan_add_test(MODULE surface NAME poisson SOURCES poisson_test.cc DEPS polescan::surface TBB::tbb)
polescan_add_test(MODULE surface NAME options_json SOURCES surface_options_json_test.cc DEPS polescan::surface)
