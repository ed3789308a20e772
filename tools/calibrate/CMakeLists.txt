polescan_add_tool(NAME calibrate SOURCES main.cc DEPS polescan::calib polescan::bundle)
