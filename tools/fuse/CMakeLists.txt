polescan_add_tool(NAME fuse SOURCES main.cc DEPS polescan::fuse polescan::bundle polescan::rig polescan::mesh)
