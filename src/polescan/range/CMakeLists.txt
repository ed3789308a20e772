# Algorithms on range images (bundle/range_bundle.h's RangeImage) that more
# than one stage needs; no HDF5 here.
polescan_add_module(NAME range
  SOURCES range_fragments.cc
  DEPS polescan::bundle)
