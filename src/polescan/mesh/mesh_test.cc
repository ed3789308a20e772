#include <cmath>
#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>

#include "polescan/mesh/closest_point.h"
#include "polescan/mesh/mesh_io.h"
#include "polescan/mesh/primitives.h"
#include "polescan/mesh/point_cloud.h"
#include "polescan/mesh/triangle_mesh.h"
#include "polescan/util/error.h"
#include "polescan/util/expect_fields.h"

namespace polescan {
namespace {

namespace fs = std::filesystem;

TriangleMesh Cube(double side) {
  TriangleMesh m;
  for (int i = 0; i < 8; ++i) m.vertices.emplace_back((i & 1) * side, ((i >> 1) & 1) * side, ((i >> 2) & 1) * side);
  // Outward counter-clockwise quads split in two.
  const int quads[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4}, {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
  for (const auto& q : quads) {
    m.faces.push_back({q[0], q[1], q[2]});
    m.faces.push_back({q[0], q[2], q[3]});
  }
  return m;
}

TEST(TriangleMesh, CubeIsClosedWithPositiveVolume) {
  const TriangleMesh cube = Cube(10);
  const MeshTopology t = AnalyzeTopology(cube);
  EXPECT_TRUE(t.IsClosedManifold()) << t.Describe();
  EXPECT_EQ(t.components, 1);
  EXPECT_NEAR(cube.SignedVolume(), 1000.0, 1e-9);
  EXPECT_NEAR(cube.SurfaceArea(), 600.0, 1e-9);
}

TEST(TriangleMesh, OpenAndFlippedMeshesAreDetected) {
  TriangleMesh open = Cube(1);
  open.faces.pop_back();
  EXPECT_EQ(AnalyzeTopology(open).boundary_edges, 3);
  TriangleMesh flipped = Cube(1);
  std::swap(flipped.faces[0][1], flipped.faces[0][2]);
  EXPECT_GT(AnalyzeTopology(flipped).inconsistent_edges, 0);
  EXPECT_FALSE(AnalyzeTopology(flipped).IsClosedManifold());
}

TEST(TriangleMesh, KeepFacesKeepsTheirVerticesInOrderOfUse) {
  const TriangleMesh cube = Cube(1);
  std::vector<char> keep(cube.faces.size(), 0);
  keep[3] = keep[2] = 1;  // the two faces of the top (z = 1: vertices 4 5 7 6)
  const TriangleMesh top = KeepFaces(cube, keep);
  ASSERT_EQ(top.num_faces(), 2);
  EXPECT_EQ(top.num_vertices(), 4);
  // Face 2 (4 5 7) comes first, then face 3 (4 7 6): vertices 4 5 7 6 become 0 1 2 3.
  EXPECT_EQ(top.faces[0], (std::array<int, 3>{0, 1, 2}));
  EXPECT_EQ(top.faces[1], (std::array<int, 3>{0, 2, 3}));
  EXPECT_EQ(top.vertices[3], cube.vertices[6]);
  EXPECT_EQ(KeepFaces(cube, std::vector<char>(cube.faces.size(), 0)).num_vertices(), 0);
  EXPECT_THROW(KeepFaces(cube, {1}), InputError);
}

TEST(MeshIo, PlyRoundTripWithLabels) {
  TriangleMesh cube = Cube(2.5);
  cube.vertex_labels = {0, 1, 2, 3, 4, 5, 6, 7};
  cube.vertex_zones = {0, 1, 2, 4, 0, 3, 0, 7};
  cube.vertex_curves = {0, 1, 0x80000000u, 0xfffffu, 0, 6, 0, 1u << 19};
  cube.vertex_support = {1, 0, 1, 1, 0, 0, 1, 1};
  const std::string path = (fs::path(::testing::TempDir()) / "cube.ply").string();
  WritePly(path, cube, {true, "test"});
  const TriangleMesh back = ReadMesh(path);
  POLESCAN_EXPECT_FIELDS_EQ(back, cube, vertex_zones, vertices, faces, vertex_labels, vertex_curves, vertex_support);
}

TEST(MeshIo, AsciiPlyAndObjWithQuads) {
  const fs::path dir = fs::path(::testing::TempDir());
  std::ofstream(dir / "quad.ply") << "ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\n"
                                     "property float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n"
                                     "0 0 0\n1 0 0\n1 1 0\n0 1 0\n4 0 1 2 3\n";
  const TriangleMesh ply = ReadMesh((dir / "quad.ply").string());
  EXPECT_EQ(ply.num_faces(), 2);
  std::ofstream(dir / "quad.obj") << "# quad\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvt 0 0\nf 1/1 2/1 3/1 -1/1\n";
  const TriangleMesh obj = ReadMesh((dir / "quad.obj").string());
  EXPECT_EQ(obj.faces, ply.faces);
  std::ofstream(dir / "bad.obj") << "v 0 0 0\nv 1 0 0\nf 1 2 9\n";
  try {
    ReadMesh((dir / "bad.obj").string());
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("bad.obj: line 3: face index 9 out of range"), std::string::npos);
  }
  EXPECT_THROW(ReadMesh((dir / "x.stl").string()), InputError);
}

}  // namespace
TEST(PointCloud, PlyRoundTripWithAndWithoutAttributes) {
  PointCloud cloud;
  for (int i = 0; i < 100; ++i) {
    cloud.Add(Eigen::Vector3f(float(i), -2.5f * float(i), 1000.125f), Eigen::Vector3f(0, 0.6f, 0.8f),
              {std::uint8_t(i), 7, 255}, std::uint8_t(i % 12), float(i) / 100);
  }
  const std::string path = (fs::path(::testing::TempDir()) / "cloud.ply").string();
  WriteCloudPly(path, cloud, "test");
  const PointCloud back = ReadCloudPly(path);
  POLESCAN_EXPECT_FIELDS_EQ(back, cloud, positions, normals, colors, views, quality);
  // 100 points of 32 bytes after the header.
  EXPECT_GT(fs::file_size(path), 3200u);
  EXPECT_LT(fs::file_size(path), 3600u);
  PointCloud bare;
  bare.positions = cloud.positions;
  WriteCloudPly(path, bare);
  const PointCloud bare_back = ReadCloudPly(path);
  EXPECT_EQ(bare_back.positions, bare.positions);
  EXPECT_TRUE(bare_back.normals.empty() && bare_back.colors.empty() && bare_back.views.empty() && bare_back.quality.empty());
  // Inconsistent attributes are a bug of the caller.
  bare.quality = {1.0f};
  EXPECT_THROW(WriteCloudPly(path, bare), InternalError);
}

TEST(PointCloud, ReadsOtherWritersPlyAndNamesErrors) {
  const std::string path = (fs::path(::testing::TempDir()) / "ascii-cloud.ply").string();
  std::ofstream(path) << "ply\nformat ascii 1.0\nelement vertex 2\nproperty double x\nproperty double y\n"
                         "property double z\nproperty double nx\nproperty double ny\nproperty double nz\n"
                         "property float intensity\nelement face 0\nproperty list uchar int vertex_indices\n"
                         "end_header\n1 2 3 0 0 1 0.5\n4 5 6 1 0 0 0.25\n";
  const PointCloud c = ReadCloudPly(path);
  ASSERT_EQ(c.size(), 2u);
  EXPECT_EQ(c.positions[1], Eigen::Vector3f(4, 5, 6));
  EXPECT_EQ(c.normals[0], Eigen::Vector3f(0, 0, 1));
  EXPECT_TRUE(c.colors.empty());
  std::ofstream(path) << "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\nend_header\n1 2\n";
  try {
    ReadCloudPly(path);
    ADD_FAILURE() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("lacks x, y or z"), std::string::npos) << e.what();
  }
}

TEST(ClosestPointGrid, MatchesBruteForceOnAnEllipsoid) {
  const TriangleMesh mesh = MakeEllipsoid(150, 100, 300, Eigen::Vector3d(10, -20, 900), 40, 60);
  const ClosestPointGrid grid(mesh, 12.0);
  std::uint64_t state = 12345;
  const auto next = [&state] {
    state = state * 6364136223846793005ULL + 1442695040888963407ULL;
    return double(state >> 11) / double(1ULL << 53);
  };
  int found = 0;
  for (int k = 0; k < 300; ++k) {
    const Eigen::Vector3d p(10 + 400 * (next() - 0.5), -20 + 300 * (next() - 0.5), 900 + 700 * (next() - 0.5));
    double brute = 1e30;
    for (int f = 0; f < mesh.num_faces(); ++f) {
      const auto& t = mesh.faces[std::size_t(f)];
      brute = std::min(brute, (ClosestPointOnTriangle(p, mesh.vertices[std::size_t(t[0])], mesh.vertices[std::size_t(t[1])],
                                                     mesh.vertices[std::size_t(t[2])]) - p).norm());
    }
    MeshPoint m;
    const bool ok = grid.Closest(p, 40.0, &m);
    EXPECT_EQ(ok, brute <= 40.0) << k;
    if (ok) {
      ++found;
      EXPECT_NEAR(m.distance, brute, 1e-9) << k;
      EXPECT_NEAR((m.point - p).norm(), m.distance, 1e-9);
    }
  }
  EXPECT_GT(found, 30);
  // Vertex, edge and face regions of one triangle.
  const Eigen::Vector3d a(0, 0, 0), b(10, 0, 0), c(0, 10, 0);
  EXPECT_LT((ClosestPointOnTriangle(Eigen::Vector3d(-5, -5, 3), a, b, c) - a).norm(), 1e-12);
  EXPECT_LT((ClosestPointOnTriangle(Eigen::Vector3d(5, -5, 3), a, b, c) - Eigen::Vector3d(5, 0, 0)).norm(), 1e-12);
  EXPECT_LT((ClosestPointOnTriangle(Eigen::Vector3d(2, 3, 7), a, b, c) - Eigen::Vector3d(2, 3, 0)).norm(), 1e-12);
  EXPECT_LT((ClosestPointOnTriangle(Eigen::Vector3d(8, 8, 0), a, b, c) - Eigen::Vector3d(5, 5, 0)).norm(), 1e-12);
}

}  // namespace polescan
