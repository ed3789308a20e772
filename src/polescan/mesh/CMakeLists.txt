polescan_add_module(NAME mesh
  SOURCES cell_map.cc closest_point.cc edge_collapse.cc face_components.cc marching_tetrahedra.cc mesh_io.cc
          mesh_options_json.cc point_grid.cc primitives.cc
          triangle_mesh.cc
  DEPS polescan::geometry polescan::util)

polescan_add_tests(MODULE mesh DEPS polescan::mesh NAMES
  mesh spatial_queries marching_tetrahedra edge_collapse)
polescan_add_test(MODULE mesh NAME options_json SOURCES mesh_options_json_test.cc DEPS polescan::mesh)
