# Google Benchmark programs (not tests): run by scripts/bench.
add_executable(polescan-decode-bench decode_benchmark.cc)
target_link_libraries(polescan-decode-bench PRIVATE polescan::decode benchmark::benchmark TBB::tbb
                      opencv_core opencv_imgproc opencv_structured_light)
# The AVX-512 kernel's loops on their own (x86-64 only; run where the CPU has AVX-512).
if(CMAKE_SYSTEM_PROCESSOR MATCHES "^(x86_64|AMD64|amd64)$")
  target_sources(polescan-decode-bench PRIVATE decode_kernel_loops_avx512.cc)
  set_source_files_properties(decode_kernel_loops_avx512.cc PROPERTIES COMPILE_OPTIONS "-march=x86-64-v4")
  target_compile_definitions(polescan-decode-bench PRIVATE POLESCAN_BENCH_KERNEL_LOOPS)
  target_include_directories(polescan-decode-bench PRIVATE ${PROJECT_SOURCE_DIR}/src ${PROJECT_BINARY_DIR}/src)
  target_link_libraries(polescan-decode-bench PRIVATE polescan_decode_kernel_options)
endif()
set_target_properties(polescan-decode-bench PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/benchmarks)

add_executable(polescan-range-bundle-bench range_bundle_benchmark.cc)
target_link_libraries(polescan-range-bundle-bench PRIVATE polescan::bundle polescan::rig benchmark::benchmark)
target_compile_definitions(polescan-range-bundle-bench PRIVATE POLESCAN_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
set_target_properties(polescan-range-bundle-bench PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/benchmarks)

# PCL's Poisson on a cloud file: a peer that scripts/bench measures against polescan-poisson-mesh.
add_executable(polescan-pcl-poisson pcl_poisson.cc)
target_link_libraries(polescan-pcl-poisson PRIVATE polescan::mesh ${PCL_LIBRARIES})
target_include_directories(polescan-pcl-poisson PRIVATE ${PCL_INCLUDE_DIRS})
target_compile_options(polescan-pcl-poisson PRIVATE -Wno-array-bounds -Wno-maybe-uninitialized)
set_target_properties(polescan-pcl-poisson PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/benchmarks)
