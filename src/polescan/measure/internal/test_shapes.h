// Closed test meshes with known slices, for the measure and body tests.
#pragma once

#include <cmath>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "polescan/mesh/triangle_mesh.h"

namespace polescan::testing {

// A prism over a counter-clockwise polygon (x, y) from z0 to z1, with `rings`
// rings of vertices (so slices at z0 + k (z1 - z0) / (rings - 1) pass through
// vertices) and caps fanned from the polygon's centroid, which must see every
// edge (a star-shaped polygon), or from `fan_centre` when given. Outward
// counter-clockwise faces.
inline TriangleMesh Prism(const std::vector<Eigen::Vector2d>& polygon, double z0, double z1, int rings = 2,
                          const Eigen::Vector2d* fan_centre = nullptr) {
  TriangleMesh m;
  const int n = int(polygon.size());
  Eigen::Vector2d centroid = Eigen::Vector2d::Zero();
  for (const auto& p : polygon) centroid += p / n;
  if (fan_centre) centroid = *fan_centre;
  for (int r = 0; r < rings; ++r) {
    const double z = z0 + (z1 - z0) * r / (rings - 1);
    for (const auto& p : polygon) m.vertices.emplace_back(p.x(), p.y(), z);
  }
  const int bottom = m.num_vertices(), top = bottom + 1;
  m.vertices.emplace_back(centroid.x(), centroid.y(), z0);
  m.vertices.emplace_back(centroid.x(), centroid.y(), z1);
  for (int r = 0; r + 1 < rings; ++r) {
    for (int i = 0; i < n; ++i) {
      const int j = (i + 1) % n;
      const int b0 = r * n + i, b1 = r * n + j, t0 = (r + 1) * n + i, t1 = (r + 1) * n + j;
      m.faces.push_back({b0, b1, t1});
      m.faces.push_back({b0, t1, t0});
    }
  }
  for (int i = 0; i < n; ++i) {
    const int j = (i + 1) % n;
    m.faces.push_back({bottom, j, i});
    m.faces.push_back({top, (rings - 1) * n + i, (rings - 1) * n + j});
  }
  return m;
}

inline std::vector<Eigen::Vector2d> Ellipse(double a, double b, int n, Eigen::Vector2d centre = Eigen::Vector2d::Zero()) {
  std::vector<Eigen::Vector2d> points;
  for (int i = 0; i < n; ++i) {
    const double t = 2 * M_PI * i / n;
    points.push_back(centre + Eigen::Vector2d(a * std::cos(t), b * std::sin(t)));
  }
  return points;
}

// A closed surface of revolution about the vertical line through `centre`:
// ring k at height profile[k].first with radius profile[k].second (heights
// increasing), n vertices per ring, capped by fans from the axis. Between
// rings the radius varies linearly; outward counter-clockwise faces.
inline TriangleMesh Revolution(const std::vector<std::pair<double, double>>& profile, int n,
                               Eigen::Vector2d centre = Eigen::Vector2d::Zero()) {
  const Eigen::Vector2d origin = Eigen::Vector2d::Zero();
  TriangleMesh m = Prism(Ellipse(1, 1, n), 0, 1, int(profile.size()), &origin);
  for (std::size_t r = 0; r < profile.size(); ++r) {
    for (int i = 0; i < n; ++i) {
      Eigen::Vector3d& v = m.vertices[r * std::size_t(n) + std::size_t(i)];
      v = Eigen::Vector3d(centre.x() + profile[r].second * v.x(), centre.y() + profile[r].second * v.y(),
                          profile[r].first);
    }
  }
  m.vertices[m.vertices.size() - 2] = Eigen::Vector3d(centre.x(), centre.y(), profile.front().first);
  m.vertices[m.vertices.size() - 1] = Eigen::Vector3d(centre.x(), centre.y(), profile.back().first);
  return m;
}

inline std::vector<Eigen::Vector2d> Rectangle(double x0, double y0, double x1, double y1) {
  return {{x0, y0}, {x1, y0}, {x1, y1}, {x0, y1}};
}

// Appends `part` to `mesh` (a union of separate closed surfaces).
inline void Append(TriangleMesh& mesh, const TriangleMesh& part) {
  const int offset = mesh.num_vertices();
  mesh.vertices.insert(mesh.vertices.end(), part.vertices.begin(), part.vertices.end());
  for (auto f : part.faces) mesh.faces.push_back({f[0] + offset, f[1] + offset, f[2] + offset});
}

// Perimeter of an ellipse with semi-axes a and b (Ramanujan's second
// approximation; relative error below 1e-9 for b / a >= 0.5).
inline double EllipsePerimeter(double a, double b) {
  const double h = (a - b) * (a - b) / ((a + b) * (a + b));
  return M_PI * (a + b) * (1 + 3 * h / (10 + std::sqrt(4 - 3 * h)));
}

}  // namespace polescan::testing
