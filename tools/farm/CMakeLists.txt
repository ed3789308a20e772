polescan_add_tool(NAME farm SOURCES main.cc DEPS polescan::farm)
target_compile_definitions(polescan-farm PRIVATE POLESCAN_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
