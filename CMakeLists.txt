cmake_minimum_required(VERSION 3.20)
# HDF5's find module needs the C language as well as C++.
project(polescan VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

# Archival re-runs must give the same bytes on other machines: no fusing of
# a * b + c into one rounding where the target has fused multiply-adds (GCC
# fuses by default there, on aarch64 for one; x86-64's baseline has none, so
# the bytes here do not change).
add_compile_options(-ffp-contract=off)

option(POLESCAN_BUILD_TESTS "Build the unit and integration tests" ON)
option(POLESCAN_BUILD_BENCHMARKS "Build the Google Benchmark programs" ON)

# Executables land in build/bin, named polescan-<stage>.
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
set(CMAKE_LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)
set(CMAKE_ARCHIVE_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)

# ---- dependencies of ../shared/TOOLCHAIN.md that the build uses, found at configure time ----
find_package(Threads REQUIRED)
find_package(OpenMP REQUIRED)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(HDF5 REQUIRED COMPONENTS C)  # the C API only (bundle/h5.h); no H5Cpp
find_package(ZLIB REQUIRED)  # capture stacks inflated in parallel (HDF5's own deflate is zlib)
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs calib3d aruco structured_light)
find_package(Ceres REQUIRED)
find_package(OpenImageIO REQUIRED)
find_package(PCL REQUIRED COMPONENTS common io filters features kdtree search surface registration)
find_package(CGAL REQUIRED)
include(CGAL_Eigen3_support)
find_package(embree 3 REQUIRED)
find_package(TBB REQUIRED)
find_package(CLI11 REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(fmt REQUIRED)
find_package(spdlog REQUIRED)
# Test and benchmark libraries only when those are built (tests/CMakeLists.txt
# finds the programs the tests run).
if(POLESCAN_BUILD_TESTS)
  find_package(GTest REQUIRED)
endif()
if(POLESCAN_BUILD_BENCHMARKS)
  find_package(benchmark REQUIRED)
endif()

include(cmake/PolescanModule.cmake)

if(POLESCAN_BUILD_TESTS)
  enable_testing()
endif()

add_subdirectory(src/polescan)
add_subdirectory(tools)
if(POLESCAN_BUILD_BENCHMARKS)
  add_subdirectory(bench)
endif()
if(POLESCAN_BUILD_TESTS)
  add_subdirectory(tests)
endif()
