polescan_add_tool(NAME make-template SOURCES main.cc DEPS polescan::fit polescan::surface polescan::simulate polescan::body)
