polescan_add_tool(NAME inspect SOURCES main.cc DEPS polescan::bundle polescan::rig polescan::decode polescan_tool_range_tables)
