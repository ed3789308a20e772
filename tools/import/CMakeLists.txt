polescan_add_tool(NAME import SOURCES main.cc DEPS polescan::import)
