polescan_add_module(NAME decode
  SOURCES whole_stripe.cc space_code.cc
  DEPS polescan::bundle polescan::rig polescan::geometry polescan::util TBB::tbb)
