# The only module that calls HDF5.
polescan_add_module(NAME bundle
  SOURCES bundle_options_json.cc capture_reader.cc capture_writer.cc chunk_filters.cc fixtures.cc h5.cc metadata.cc range_metadata.cc
          range_reader.cc range_sample.cc range_writer.cc
          shared_layout.cc test_card.cc truth_bundle.cc
  DEPS polescan::rig polescan::geometry polescan::util
  PRIVATE_DEPS hdf5::hdf5 TBB::tbb ZLIB::ZLIB)

polescan_add_tests(MODULE bundle DEPS polescan::bundle NAMES capture_bundle fixtures kill_during_write mutation)
# The range bundle test edits files with HDF5 to make ones no writer would.
polescan_add_test(MODULE bundle NAME range_bundle SOURCES range_bundle_test.cc DEPS polescan::bundle hdf5::hdf5)
polescan_add_test(MODULE bundle NAME options_json SOURCES bundle_options_json_test.cc DEPS polescan::bundle)
