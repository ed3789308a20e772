polescan_add_tool(NAME inspect SOURCES main.cc DEPS polescan::bundle polescan::rig)
