polescan_add_tool(NAME acquire SOURCES main.cc DEPS polescan::simulate polescan::body polescan::rig)
