polescan_add_tool(NAME body SOURCES main.cc DEPS polescan::body polescan::measure polescan::mesh)
