# Google Benchmark programs (not tests): run by scripts/bench.
add_executable(polescan-decode-bench decode_benchmark.cc)
target_link_libraries(polescan-decode-bench PRIVATE polescan::decode benchmark::benchmark TBB::tbb
                      opencv_core opencv_imgproc opencv_structured_light)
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
