polescan_add_tool(NAME decode SOURCES main.cc DEPS polescan::decode polescan::bundle polescan_tool_range_tables)
