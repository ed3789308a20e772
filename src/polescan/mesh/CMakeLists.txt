polescan_add_module(NAME mesh
  SOURCES closest_point.cc mesh_io.cc primitives.cc triangle_mesh.cc
  DEPS polescan::geometry polescan::util)

polescan_add_test(MODULE mesh NAME mesh SOURCES mesh_test.cc DEPS polescan::mesh)
