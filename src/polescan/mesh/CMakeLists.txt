polescan_add_module(NAME mesh
  SOURCES cell_map.cc closest_point.cc edge_collapse.cc marching_tetrahedra.cc mesh_io.cc mesh_options_json.cc point_grid.cc primitives.cc
          triangle_mesh.cc
  DEPS polescan::geometry polescan::util)

polescan_add_test(MODULE mesh NAME mesh SOURCES mesh_test.cc DEPS polescan::mesh)
polescan_add_test(MODULE mesh NAME spatial_queries SOURCES spatial_queries_test.cc DEPS polescan::mesh)
polescan_add_test(MODULE mesh NAME marching_tetrahedra SOURCES marching_tetrahedra_test.cc DEPS polescan::mesh)
polescan_add_test(MODULE mesh NAME edge_collapse SOURCES edge_collapse_test.cc DEPS polescan::mesh)
polescan_add_test(MODULE mesh NAME options_json SOURCES mesh_options_json_test.cc DEPS polescan::mesh)
