polescan_add_module(NAME simulate
  SOURCES acquire.cc simulate_options_json.cc mesh_views.cc placement.cc plan.cc ray_scene.cc render.cc subject.cc
          sway.cc
  DEPS polescan::bundle polescan::rig polescan::mesh polescan::measure polescan::util TBB::tbb
  PRIVATE_DEPS embree opencv_core opencv_aruco opencv_imgcodecs)

polescan_add_test(MODULE simulate NAME render SOURCES render_test.cc DEPS polescan::simulate)
polescan_add_test(MODULE simulate NAME options_json SOURCES simulate_options_json_test.cc DEPS polescan::simulate)
