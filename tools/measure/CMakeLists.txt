polescan_add_tool(NAME measure SOURCES main.cc DEPS polescan::fit polescan::measure polescan::mesh)
