polescan_add_tool(NAME fit-model SOURCES main.cc DEPS polescan::fit polescan::fuse polescan::simulate polescan::mesh)
target_compile_definitions(polescan-fit-model PRIVATE POLESCAN_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
