# Thin CLIs: parse -> Options -> Check() -> Run<Stage>() -> exit code.
add_library(polescan_tool_common STATIC common/cli.cc common/summary.cc)
target_link_libraries(polescan_tool_common PUBLIC polescan::util CLI11::CLI11 TBB::tbb OpenMP::OpenMP_CXX)
target_include_directories(polescan_tool_common PUBLIC ${PROJECT_SOURCE_DIR})
# The estimate and reason tables of range images (decode, inspect).
add_library(polescan_tool_range_tables STATIC common/range_tables.cc)
target_link_libraries(polescan_tool_range_tables PUBLIC polescan::bundle nlohmann_json::nlohmann_json fmt::fmt)
target_include_directories(polescan_tool_range_tables PUBLIC ${PROJECT_SOURCE_DIR})

add_subdirectory(inspect)
add_subdirectory(make-fixtures)
add_subdirectory(body)
add_subdirectory(acquire)
add_subdirectory(plan)
add_subdirectory(decode)
add_subdirectory(import)
add_subdirectory(calibrate)
add_subdirectory(fuse)
add_subdirectory(poisson-mesh)
add_subdirectory(make-template)
add_subdirectory(fit-model)
add_subdirectory(measure)
add_subdirectory(farm)
add_subdirectory(verify)

# `cmake --build build --target tools`: every tool and nothing else (no tests,
# no benchmarks), what scripts/demo needs.
get_property(polescan_tools GLOBAL PROPERTY POLESCAN_TOOLS)
add_custom_target(tools DEPENDS ${polescan_tools})
