polescan_add_module(NAME decode
  SOURCES whole_stripe.cc
  DEPS polescan::bundle polescan::rig polescan::geometry polescan::util TBB::tbb)
