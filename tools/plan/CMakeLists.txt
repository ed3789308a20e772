polescan_add_tool(NAME plan SOURCES main.cc DEPS polescan::simulate polescan::body polescan::rig)
