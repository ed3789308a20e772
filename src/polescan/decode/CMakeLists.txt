# The decoder's per-tile kernel is compiled once per instruction set and chosen
# by the CPU at run time (space_code_kernel.h). Its loops are written to
# vectorise, which needs the compiler free to evaluate both sides of a select
# (no FP traps, no errno from sqrt; polescan never relies on either); `omp simd`
# marks them (no OpenMP runtime). -ffp-contract=off keeps a * b + c two
# roundings on every instruction set, so that all of them give the same bytes.
set(decode_kernel_options -fno-trapping-math -fno-math-errno -fopenmp-simd -ffp-contract=off)
# The same options for code that compiles the kernel's loops elsewhere (the
# benchmark of the loops on their own, bench/).
add_library(polescan_decode_kernel_options INTERFACE)
target_compile_options(polescan_decode_kernel_options INTERFACE ${decode_kernel_options})
add_library(polescan_decode_kernels OBJECT space_code_tile_generic.cc)
set(decode_x86 OFF)
if(CMAKE_SYSTEM_PROCESSOR MATCHES "^(x86_64|AMD64|amd64)$")
  set(decode_x86 ON)
  target_sources(polescan_decode_kernels PRIVATE space_code_tile_avx2.cc space_code_tile_avx512.cc)
  set_source_files_properties(space_code_tile_avx2.cc PROPERTIES COMPILE_OPTIONS "-march=x86-64-v3")
  set_source_files_properties(space_code_tile_avx512.cc PROPERTIES COMPILE_OPTIONS "-march=x86-64-v4")
endif()
target_include_directories(polescan_decode_kernels PRIVATE ${PROJECT_SOURCE_DIR}/src ${PROJECT_BINARY_DIR}/src)
target_link_libraries(polescan_decode_kernels PRIVATE polescan::rig polescan::geometry)
target_compile_options(polescan_decode_kernels PRIVATE ${POLESCAN_WARNINGS} ${decode_kernel_options})
set_target_properties(polescan_decode_kernels PROPERTIES POSITION_INDEPENDENT_CODE ON)

polescan_add_module(NAME decode
  SOURCES space_code.cc decode_capture.cc decode_options_json.cc optics.cc truth_check.cc $<TARGET_OBJECTS:polescan_decode_kernels>
  DEPS polescan::range polescan::bundle polescan::rig polescan::geometry polescan::util TBB::tbb)
if(decode_x86)
  target_compile_definitions(polescan_decode PRIVATE POLESCAN_DECODE_X86_KERNELS)
endif()

polescan_add_test(MODULE decode NAME space_code SOURCES space_code_test.cc DEPS polescan::decode)
polescan_add_test(MODULE decode NAME options_json SOURCES decode_options_json_test.cc DEPS polescan::decode)
polescan_add_test(MODULE decode NAME floating_fragments SOURCES floating_fragments_test.cc DEPS polescan::decode)
