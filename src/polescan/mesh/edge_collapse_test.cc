#include "polescan/mesh/edge_collapse.h"

#include <cmath>

#include <gtest/gtest.h>

#include "polescan/mesh/marching_tetrahedra.h"

namespace polescan {
namespace {

TriangleMesh Sphere(double radius) {
  const BatchField field = [radius](const std::vector<Eigen::Vector3d>& points, std::vector<double>* values) {
    values->resize(points.size());
    for (std::size_t i = 0; i < points.size(); ++i) (*values)[i] = points[i].norm() - radius;
  };
  return MarchTetrahedra(field, Eigen::AlignedBox3d(Eigen::Vector3d::Constant(-radius - 10),
                                                    Eigen::Vector3d::Constant(radius + 10)),
                         MarchingOptions());
}

TEST(EdgeCollapse, KeepsAClosedManifoldOnTheSurfaceWithFewerVertices) {
  TriangleMesh mesh = Sphere(60);
  mesh.vertex_labels.assign(mesh.vertices.size(), 7);
  const double volume = mesh.SignedVolume();
  const EdgeCollapseSummary s = CollapseShortEdges(&mesh, 0.45 * 3.5, 2);
  const MeshTopology t = AnalyzeTopology(mesh);
  EXPECT_TRUE(t.IsClosedManifold()) << t.Describe();
  EXPECT_EQ(t.components, 1);
  EXPECT_EQ(t.unreferenced_vertices, 0);
  EXPECT_LT(s.vertices_after, 0.65 * s.vertices_before);
  EXPECT_EQ(mesh.num_vertices(), s.vertices_after);
  // The midpoint of an edge under 1.6 mm is within L^2 / (8 r) = 0.005 mm of
  // the sphere; a vertex collapsed into several times drifts a few times that,
  // on top of the marching tetrahedra's own 0.03 mm.
  for (const auto& v : mesh.vertices) ASSERT_NEAR(v.norm(), 60, 0.08);
  EXPECT_NEAR(mesh.SignedVolume(), volume, 1e-3 * volume);
  ASSERT_EQ(mesh.vertex_labels.size(), mesh.vertices.size());
  EXPECT_EQ(mesh.vertex_labels.front(), 7);
}

TEST(EdgeCollapse, LeavesFrozenVerticesAlone) {
  TriangleMesh mesh = Sphere(60);
  const TriangleMesh before = mesh;
  auto frozen = [](const Eigen::Vector3d& p) { return std::abs(p.z()) < 10; };
  CollapseShortEdges(&mesh, 0.45 * 3.5, 2, frozen);
  std::vector<Eigen::Vector3d> kept_before, kept_after;
  for (const auto& v : before.vertices) {
    if (frozen(v)) kept_before.push_back(v);
  }
  for (const auto& v : mesh.vertices) {
    if (frozen(v)) kept_after.push_back(v);
  }
  // The same band, in the same order (survivors keep their order).
  EXPECT_EQ(kept_before, kept_after);
  EXPECT_TRUE(AnalyzeTopology(mesh).IsClosedManifold());
}

}  // namespace
}  // namespace polescan
