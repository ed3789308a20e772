// Triangle meshes in millimetres: the subject surfaces of the simulator, the
// truth meshes, and (later) reconstructed and fitted bodies.
//
//   vertices  #V x 3 positions (mm)
//   faces     #F x 3 vertex indices, counter-clockwise seen from outside
//             (so the right-hand normal points out of a closed surface)
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "polescan/geometry/rigid3.h"

namespace polescan {

struct TriangleMesh {
  std::vector<Eigen::Vector3d> vertices;
  std::vector<std::array<int, 3>> faces;
  // Optional per-vertex integer labels (body regions); empty or #V long.
  std::vector<std::int32_t> vertex_labels;
  // Optional per-vertex zone bits (BodyZone: under the chin, armpits, groin); empty or #V long.
  std::vector<std::uint8_t> vertex_zones;
  // Optional per-vertex feature-curve membership, bit c for curve c (a body
  // template's and a fitted body's curves); empty or #V long.
  std::vector<std::uint32_t> vertex_curves;
  // Optional per-vertex data support (a fitted body: 1 where scan data held the
  // vertex, 0 where the template bridged a hole); empty or #V long.
  std::vector<std::uint8_t> vertex_support;

  int num_vertices() const { return int(vertices.size()); }
  int num_faces() const { return int(faces.size()); }
  Eigen::Vector3d FaceNormal(int face) const;  // unit, outward for counter-clockwise faces
  double FaceArea(int face) const;
  std::vector<Eigen::Vector3d> VertexNormals() const;  // area-weighted, unit
  Eigen::Vector3d Min() const;
  Eigen::Vector3d Max() const;
  double SurfaceArea() const;
  // Signed volume (positive for a closed, outward-oriented mesh), mm^3.
  double SignedVolume() const;
  void Transform(const Rigid3d& target_from_mesh);
  void Scale(double factor);
};

// The faces of `mesh` whose entry in `keep` (#F) is non-zero, in their order,
// with the vertices they use, numbered in order of first use. Labels and zones
// are not carried over.
TriangleMesh KeepFaces(const TriangleMesh& mesh, const std::vector<char>& keep);

// Topology of a mesh: a closed 2-manifold has every edge shared by exactly two
// faces, traversed in opposite directions.
struct MeshTopology {
  int boundary_edges = 0;       // edges of one face only (holes)
  int non_manifold_edges = 0;   // edges of three or more faces
  int inconsistent_edges = 0;   // edges traversed the same way by both faces (flipped faces)
  int degenerate_faces = 0;     // repeated vertex indices or zero area
  int unreferenced_vertices = 0;
  int components = 0;           // face-connected components
  bool IsClosedManifold() const {
    return boundary_edges == 0 && non_manifold_edges == 0 && inconsistent_edges == 0 && degenerate_faces == 0;
  }
  std::string Describe() const;
};
MeshTopology AnalyzeTopology(const TriangleMesh& mesh);

}  // namespace polescan
