polescan_add_tool(NAME poisson-mesh SOURCES main.cc DEPS polescan::surface polescan::mesh polescan::fuse)
