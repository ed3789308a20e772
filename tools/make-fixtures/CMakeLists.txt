polescan_add_tool(NAME make-fixtures SOURCES main.cc DEPS polescan::bundle polescan::rig)
