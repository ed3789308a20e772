#include "polescan/mesh/triangle_mesh.h"

#include <algorithm>
#include <numeric>
#include <cstdint>

#include <Eigen/Geometry>

#include "polescan/util/error.h"

namespace polescan {

Eigen::Vector3d TriangleMesh::FaceNormal(int face) const {
  const auto& f = faces[std::size_t(face)];
  const Eigen::Vector3d n = (vertices[f[1]] - vertices[f[0]]).cross(vertices[f[2]] - vertices[f[0]]);
  const double length = n.norm();
  return length > 0 ? Eigen::Vector3d(n / length) : Eigen::Vector3d::Zero();
}

double TriangleMesh::FaceArea(int face) const {
  const auto& f = faces[std::size_t(face)];
  return 0.5 * (vertices[f[1]] - vertices[f[0]]).cross(vertices[f[2]] - vertices[f[0]]).norm();
}

std::vector<Eigen::Vector3d> TriangleMesh::VertexNormals() const {
  std::vector<Eigen::Vector3d> normals(vertices.size(), Eigen::Vector3d::Zero());
  for (const auto& f : faces) {
    const Eigen::Vector3d n = (vertices[f[1]] - vertices[f[0]]).cross(vertices[f[2]] - vertices[f[0]]);
    for (int k = 0; k < 3; ++k) normals[std::size_t(f[k])] += n;  // |n| = 2 x area: area weighting
  }
  for (auto& n : normals) {
    const double length = n.norm();
    if (length > 0) n /= length;
  }
  return normals;
}

Eigen::Vector3d TriangleMesh::Min() const {
  Eigen::Vector3d m = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity());
  for (const auto& v : vertices) m = m.cwiseMin(v);
  return m;
}

Eigen::Vector3d TriangleMesh::Max() const {
  Eigen::Vector3d m = Eigen::Vector3d::Constant(-std::numeric_limits<double>::infinity());
  for (const auto& v : vertices) m = m.cwiseMax(v);
  return m;
}

double TriangleMesh::SurfaceArea() const {
  double area = 0;
  for (int f = 0; f < num_faces(); ++f) area += FaceArea(f);
  return area;
}

double TriangleMesh::SignedVolume() const {
  double volume = 0;
  for (const auto& f : faces) volume += vertices[f[0]].dot(vertices[f[1]].cross(vertices[f[2]]));
  return volume / 6.0;
}

void TriangleMesh::Transform(const Rigid3d& target_from_mesh) {
  for (auto& v : vertices) v = target_from_mesh * v;
}

void TriangleMesh::Scale(double factor) {
  for (auto& v : vertices) v *= factor;
}

TriangleMesh KeepFaces(const TriangleMesh& mesh, const std::vector<char>& keep) {
  Require(keep.size() == mesh.faces.size(), "KeepFaces: one keep flag per face");
  TriangleMesh kept;
  std::vector<int> renumbered(mesh.vertices.size(), -1);
  for (std::size_t f = 0; f < mesh.faces.size(); ++f) {
    if (!keep[f]) continue;
    std::array<int, 3> face;
    for (std::size_t k = 0; k < 3; ++k) {
      int& index = renumbered[std::size_t(mesh.faces[f][k])];
      if (index < 0) {
        index = kept.num_vertices();
        kept.vertices.push_back(mesh.vertices[std::size_t(mesh.faces[f][k])]);
      }
      face[k] = index;
    }
    kept.faces.push_back(face);
  }
  return kept;
}

std::string MeshTopology::Describe() const {
  return std::to_string(boundary_edges) + " boundary edges, " + std::to_string(non_manifold_edges) +
         " non-manifold edges, " + std::to_string(inconsistent_edges) + " inconsistently oriented edges, " +
         std::to_string(degenerate_faces) + " degenerate faces, " + std::to_string(components) + " components";
}

MeshTopology AnalyzeTopology(const TriangleMesh& mesh) {
  MeshTopology t;
  // Every face edge listed under its lower vertex (counting sort: the lists of
  // all vertices in one array), as its upper vertex times 2 plus 1 when the face
  // runs it downwards. Within a vertex's list the entries of one undirected edge
  // are then adjacent once sorted; an edge is closed-manifold when it has
  // exactly one upward and one downward entry. (A hash map of the edges took
  // ten times as long: 0.9 s for a 2.4 M-face mesh.)
  const std::size_t nv = mesh.vertices.size();
  std::vector<std::uint32_t> start(nv + 1, 0);
  std::vector<char> referenced(nv, 0);
  for (int fi = 0; fi < mesh.num_faces(); ++fi) {
    const auto& f = mesh.faces[std::size_t(fi)];
    if (f[0] == f[1] || f[1] == f[2] || f[0] == f[2] || mesh.FaceArea(fi) == 0) ++t.degenerate_faces;
    for (int k = 0; k < 3; ++k) {
      referenced[std::size_t(f[k])] = 1;
      ++start[std::size_t(std::min(f[k], f[(k + 1) % 3])) + 1];
    }
  }
  std::partial_sum(start.begin(), start.end(), start.begin());
  std::vector<std::uint32_t> entries(start.back());
  {
    std::vector<std::uint32_t> cursor(start.begin(), start.end() - 1);
    for (const auto& f : mesh.faces) {
      for (int k = 0; k < 3; ++k) {
        const int a = f[k], b = f[(k + 1) % 3];
        entries[cursor[std::size_t(std::min(a, b))]++] = std::uint32_t(std::max(a, b)) << 1 | std::uint32_t(a > b);
      }
    }
  }
  for (std::size_t v = 0; v < nv; ++v) {
    const auto begin = entries.begin() + start[v], end = entries.begin() + start[v + 1];
    std::sort(begin, end);
    for (auto e = begin; e != end;) {
      const std::uint32_t upper = *e >> 1;
      int forward = 0, backward = 0;
      for (; e != end && *e >> 1 == upper; ++e) (*e & 1 ? backward : forward)++;
      const int total = forward + backward;
      if (total == 1) ++t.boundary_edges;
      else if (total > 2) ++t.non_manifold_edges;
      else if (forward != 1) ++t.inconsistent_edges;
    }
  }
  t.unreferenced_vertices = int(std::count(referenced.begin(), referenced.end(), 0));
  // Components by union-find over faces sharing vertices.
  std::vector<int> parent(mesh.vertices.size());
  std::iota(parent.begin(), parent.end(), 0);
  auto find = [&](int x) {
    while (parent[std::size_t(x)] != x) x = parent[std::size_t(x)] = parent[std::size_t(parent[std::size_t(x)])];
    return x;
  };
  for (const auto& f : mesh.faces) {
    parent[std::size_t(find(f[1]))] = find(f[0]);
    parent[std::size_t(find(f[2]))] = find(f[0]);
  }
  for (std::size_t v = 0; v < mesh.vertices.size(); ++v) {
    if (referenced[v] && find(int(v)) == int(v)) ++t.components;
  }
  return t;
}

}  // namespace polescan
