#include "polescan/mesh/primitives.h"

#include <cmath>
#include <utility>

namespace polescan {

TriangleMesh MakeEllipsoid(double a, double b, double c, const Eigen::Vector3d& centre, int rings, int sectors) {
  TriangleMesh m;
  m.vertices.push_back(centre + Eigen::Vector3d(0, 0, -c));
  for (int i = 1; i < rings; ++i) {
    const double theta = M_PI * i / rings;
    for (int j = 0; j < sectors; ++j) {
      const double phi = 2 * M_PI * j / sectors;
      m.vertices.push_back(centre + Eigen::Vector3d(a * std::sin(theta) * std::cos(phi), b * std::sin(theta) * std::sin(phi),
                                                    -c * std::cos(theta)));
    }
  }
  m.vertices.push_back(centre + Eigen::Vector3d(0, 0, c));
  const int top = int(m.vertices.size()) - 1;
  auto ring = [&](int i, int j) { return 1 + (i - 1) * sectors + (j % sectors); };
  for (int j = 0; j < sectors; ++j) m.faces.push_back({0, ring(1, j + 1), ring(1, j)});
  for (int i = 1; i + 1 < rings; ++i) {
    for (int j = 0; j < sectors; ++j) {
      m.faces.push_back({ring(i, j), ring(i, j + 1), ring(i + 1, j + 1)});
      m.faces.push_back({ring(i, j), ring(i + 1, j + 1), ring(i + 1, j)});
    }
  }
  for (int j = 0; j < sectors; ++j) m.faces.push_back({top, ring(rings - 1, j), ring(rings - 1, j + 1)});
  return m;
}

TriangleMesh MakeSlab(const Rigid3d& world_from_box, double hx, double hy, double depth) {
  TriangleMesh m;
  for (int i = 0; i < 8; ++i) {
    const Eigen::Vector3d corner((i & 1) ? hx : -hx, (i & 2) ? hy : -hy, (i & 4) ? depth : 0.0);
    m.vertices.push_back(world_from_box * corner);
  }
  const int quads[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4}, {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
  for (const auto& q : quads) {
    m.faces.push_back({q[0], q[1], q[2]});
    m.faces.push_back({q[0], q[2], q[3]});
  }
  if (m.SignedVolume() < 0) {
    for (auto& f : m.faces) std::swap(f[1], f[2]);
  }
  return m;
}

}  // namespace polescan
