polescan_add_tool(NAME verify SOURCES main.cc DEPS polescan::farm)
target_compile_definitions(polescan-verify PRIVATE POLESCAN_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
