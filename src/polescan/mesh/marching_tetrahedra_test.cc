#include "polescan/mesh/marching_tetrahedra.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <set>

#include <gtest/gtest.h>


namespace polescan {
namespace {

BatchField Field(std::function<double(const Eigen::Vector3d&)> f) {
  return [f](const std::vector<Eigen::Vector3d>& points, std::vector<double>* values) {
    values->resize(points.size());
    for (std::size_t i = 0; i < points.size(); ++i) (*values)[i] = f(points[i]);
  };
}

double Sphere(const Eigen::Vector3d& p, const Eigen::Vector3d& c, double r) { return (p - c).norm() - r; }

TEST(MarchingTetrahedra, SphereIsClosedAndAccurate) {
  const Eigen::Vector3d centre(10.3, -4.1, 250.7);
  const double radius = 100;
  MarchingOptions options;
  MarchingSummary summary;
  const TriangleMesh mesh = MarchTetrahedra(Field([&](const Eigen::Vector3d& p) { return Sphere(p, centre, radius); }),
                                            Eigen::AlignedBox3d(centre.array() - 120, centre.array() + 120), options,
                                            nullptr, {}, &summary);
  const MeshTopology t = AnalyzeTopology(mesh);
  EXPECT_TRUE(t.IsClosedManifold()) << t.Describe();
  EXPECT_EQ(t.components, 1);
  EXPECT_EQ(t.unreferenced_vertices, 0);
  // Vertices interpolate a distance field linearly along 3.5 mm edges: the
  // error is second order in the spacing, h^2 / (8 r) ~ 0.02 mm here.
  for (const auto& v : mesh.vertices) ASSERT_NEAR((v - centre).norm(), radius, 0.05);
  // Flat triangles inside a sphere: the volume is a little short.
  const double volume = 4.0 / 3.0 * M_PI * radius * radius * radius;
  EXPECT_GT(mesh.SignedVolume(), 0.995 * volume);
  EXPECT_LT(mesh.SignedVolume(), volume);
  EXPECT_EQ(summary.grown_cells, 0);
  // From one seed on the surface, growing alone finds the same cells, hence the same mesh.
  MarchingSummary seeded_summary;
  const TriangleMesh seeded = MarchTetrahedra(Field([&](const Eigen::Vector3d& p) { return Sphere(p, centre, radius); }),
                                              Eigen::AlignedBox3d(centre.array() - 120, centre.array() + 120), options,
                                              nullptr, {centre + Eigen::Vector3d(0, 0, radius)}, &seeded_summary);
  EXPECT_EQ(seeded.vertices, mesh.vertices);
  EXPECT_EQ(seeded.faces, mesh.faces);
  EXPECT_LT(seeded_summary.evaluations, summary.evaluations / 2);
}

TEST(MarchingTetrahedra, TorusHasGenusOne) {
  auto torus = [](const Eigen::Vector3d& p) {
    const double q = std::hypot(p.x(), p.y()) - 80;
    return std::hypot(q, p.z()) - 25;
  };
  const TriangleMesh mesh =
      MarchTetrahedra(Field(torus), Eigen::AlignedBox3d(Eigen::Vector3d(-120, -120, -40), Eigen::Vector3d(120, 120, 40)),
                      MarchingOptions());
  EXPECT_TRUE(AnalyzeTopology(mesh).IsClosedManifold());
  // Euler characteristic V - E + F = 0 for a torus; E = 3F/2 on a closed mesh.
  EXPECT_EQ(mesh.num_vertices() - 3 * mesh.num_faces() / 2 + mesh.num_faces(), 0);
}

TEST(MarchingTetrahedra, SeparatePartsAndNodesOnTheSurface) {
  // Two spheres whose surfaces pass exactly through lattice nodes (radius a
  // multiple of the spacing): no degenerate faces.
  MarchingOptions options;
  options.spacing_mm = 4;
  auto two = [](const Eigen::Vector3d& p) {
    return std::min(Sphere(p, {0, 0, 0}, 40), Sphere(p, {200, 0, 0}, 20));
  };
  const TriangleMesh mesh =
      MarchTetrahedra(Field(two), Eigen::AlignedBox3d(Eigen::Vector3d(-60, -60, -60), Eigen::Vector3d(260, 60, 60)), options);
  const MeshTopology t = AnalyzeTopology(mesh);
  EXPECT_TRUE(t.IsClosedManifold()) << t.Describe();
  EXPECT_EQ(t.components, 2);
}

TEST(MarchingTetrahedra, RegionOfInterestGivesTheSameTrianglesAtThePlane) {
  // A slab meshed alone has exactly the triangles of the whole mesh there, so
  // a slice through it is the same.
  auto capsule = [](const Eigen::Vector3d& p) {
    const double z = std::clamp(p.z(), 0.0, 400.0);
    return Eigen::Vector3d(p.x() / 1.3, p.y(), p.z() - z).norm() - 60;
  };
  const Eigen::AlignedBox3d bounds(Eigen::Vector3d(-150, -150, -100), Eigen::Vector3d(150, 150, 500));
  const TriangleMesh whole = MarchTetrahedra(Field(capsule), bounds, MarchingOptions());
  const double z = 201.3;
  const CellFilter near_plane = [&](const Eigen::Vector3d& lo, const Eigen::Vector3d& hi) {
    return lo.z() <= z + 4 && hi.z() >= z - 4;
  };
  const TriangleMesh slab = MarchTetrahedra(Field(capsule), bounds, MarchingOptions(), near_plane);
  EXPECT_LT(slab.num_faces(), whole.num_faces() / 10);
  // The triangles that cross the plane, as vertex positions: the slice of
  // each mesh is made of exactly these.
  const auto crossing = [z](const TriangleMesh& mesh) {
    std::set<std::array<double, 9>> faces;
    for (const auto& face : mesh.faces) {
      double lo = 1e30, hi = -1e30;
      std::array<double, 9> key{};
      for (int k = 0; k < 3; ++k) {
        const Eigen::Vector3d& v = mesh.vertices[std::size_t(face[std::size_t(k)])];
        lo = std::min(lo, v.z());
        hi = std::max(hi, v.z());
        for (int a = 0; a < 3; ++a) key[std::size_t(3 * k + a)] = v[a];
      }
      if (lo <= z && hi >= z) faces.insert(key);
    }
    return faces;
  };
  const auto a = crossing(whole), b = crossing(slab);
  EXPECT_GT(a.size(), 50u);
  EXPECT_EQ(a, b);
}

}  // namespace
}  // namespace polescan
