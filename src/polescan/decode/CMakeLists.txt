polescan_add_module(NAME decode
  SOURCES space_code.cc decode_capture.cc truth_check.cc
  DEPS polescan::bundle polescan::rig polescan::geometry polescan::util TBB::tbb)

# The decoder's loops are written to vectorise; that needs the compiler free to
# evaluate both sides of a select (no FP traps, no errno from sqrt), which
# polescan never relies on; `omp simd` marks the loops (no OpenMP runtime).
set_source_files_properties(space_code.cc PROPERTIES COMPILE_OPTIONS "-fno-trapping-math;-fno-math-errno;-fopenmp-simd")

polescan_add_test(MODULE decode NAME space_code SOURCES space_code_test.cc DEPS polescan::decode)
polescan_add_test(MODULE decode NAME floating_fragments SOURCES floating_fragments_test.cc DEPS polescan::decode)
