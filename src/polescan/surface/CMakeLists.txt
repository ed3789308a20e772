# Surfaces from oriented clouds: screened Poisson reconstruction, trimming, accuracy against a true surface.
polescan_add_module(NAME surface
  SOURCES isotropic_remesh.cc mesh_accuracy.cc poisson.cc sample_cloud.cc surface_options_json.cc
          internal/poisson_extract.cc internal/poisson_lattice.cc internal/poisson_solve.cc
  DEPS polescan::mesh polescan::util
  PRIVATE_DEPS TBB::tbb CGAL::CGAL)

polescan_add_test(MODULE surface NAME poisson SOURCES poisson_test.cc DEPS polescan::surface polescan::body TBB::tbb)
polescan_add_test(MODULE surface NAME options_json SOURCES surface_options_json_test.cc DEPS polescan::surface)
