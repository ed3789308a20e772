#include "polescan/surface/isotropic_remesh.h"

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Polygon_mesh_processing/remesh.h>
#include <CGAL/Random.h>
#include <CGAL/Surface_mesh.h>

#include <array>
#include <cmath>
#include <string>

#include "polescan/util/error.h"

namespace polescan {
namespace {

using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;
using Mesh = CGAL::Surface_mesh<Kernel::Point_3>;

}  // namespace

void RemeshOptions::Check() const {
  if (!(target_edge_mm > 0) || !std::isfinite(target_edge_mm)) {
    throw InputError("remesh: target_edge_mm: must be > 0, got " + std::to_string(target_edge_mm));
  }
  if (iterations < 1 || iterations > 100) {
    throw InputError("remesh: iterations: must be 1 to 100, got " + std::to_string(iterations));
  }
}

RemeshResult RemeshIsotropic(const TriangleMesh& input, const std::vector<int>& face_patches,
                             const RemeshOptions& options) {
  options.Check();
  if (face_patches.size() != input.faces.size()) {
    throw InputError("remesh: face_patches: " + std::to_string(face_patches.size()) + " ids for " +
                     std::to_string(input.faces.size()) + " faces");
  }
  const MeshTopology topology = AnalyzeTopology(input);
  if (!topology.IsClosedManifold()) throw InputError("remesh: mesh: " + topology.Describe());

  Mesh mesh;
  std::vector<Mesh::Vertex_index> vertex(input.vertices.size());
  for (std::size_t v = 0; v < input.vertices.size(); ++v) {
    const Eigen::Vector3d& p = input.vertices[v];
    vertex[v] = mesh.add_vertex(Kernel::Point_3(p.x(), p.y(), p.z()));
  }
  auto patch = mesh.add_property_map<Mesh::Face_index, int>("f:patch", -1).first;
  for (std::size_t f = 0; f < input.faces.size(); ++f) {
    const auto& t = input.faces[f];
    const Mesh::Face_index face = mesh.add_face(vertex[t[0]], vertex[t[1]], vertex[t[2]]);
    if (face == Mesh::null_face()) throw InputError("remesh: mesh: face " + std::to_string(f) + " is not manifold");
    patch[face] = face_patches[f];
  }

  namespace PMP = CGAL::Polygon_mesh_processing;
  CGAL::get_default_random() = CGAL::Random(1);  // whatever CGAL draws, the same every run
  PMP::isotropic_remeshing(faces(mesh), options.target_edge_mm, mesh,
                           CGAL::parameters::number_of_iterations(static_cast<unsigned>(options.iterations))
                               .face_patch_map(patch)
                               .protect_constraints(false)
                               .relax_constraints(false));
  mesh.collect_garbage();

  RemeshResult result;
  result.mesh.vertices.reserve(mesh.number_of_vertices());
  for (const Mesh::Vertex_index v : mesh.vertices()) {
    const Kernel::Point_3& p = mesh.point(v);
    result.mesh.vertices.emplace_back(p.x(), p.y(), p.z());
  }
  result.mesh.faces.reserve(mesh.number_of_faces());
  result.face_patches.reserve(mesh.number_of_faces());
  for (const Mesh::Face_index f : mesh.faces()) {
    std::array<int, 3> t{};
    int k = 0;
    for (const Mesh::Vertex_index v : vertices_around_face(mesh.halfedge(f), mesh)) t[k++] = int(v.idx());
    result.mesh.faces.push_back(t);
    result.face_patches.push_back(patch[f]);
  }
  return result;
}

}  // namespace polescan
