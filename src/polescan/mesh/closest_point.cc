#include "polescan/mesh/closest_point.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <utility>

namespace polescan {

Eigen::Vector3d ClosestPointOnTriangle(const Eigen::Vector3d& p, const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                                       const Eigen::Vector3d& c) {
  // Voronoi regions of the vertices, edges and face, in barycentric terms.
  const Eigen::Vector3d ab = b - a, ac = c - a, ap = p - a;
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0 && d2 <= 0) return a;
  const Eigen::Vector3d bp = p - b;
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0 && d4 <= d3) return b;
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) return a + ab * (d1 / (d1 - d3));
  const Eigen::Vector3d cp = p - c;
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0 && d5 <= d6) return c;
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) return a + ac * (d2 / (d2 - d6));
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) return b + (c - b) * ((d4 - d3) / ((d4 - d3) + (d5 - d6)));
  const double denominator = va + vb + vc;
  if (!(std::abs(denominator) > 0)) return a;  // degenerate triangle
  const double v = vb / denominator, w = vc / denominator;
  return a + ab * v + ac * w;
}

namespace {

Eigen::Vector3i CellOf(const Eigen::Vector3d& p, double cell) { return (p / cell).array().floor().cast<int>(); }

}  // namespace

ClosestPointGrid::ClosestPointGrid(const TriangleMesh& mesh, double cell_mm) : mesh_(mesh), cell_(cell_mm) {
  std::vector<std::pair<std::uint64_t, std::int32_t>> keyed;
  keyed.reserve(std::size_t(mesh.num_faces()) * 2);
  for (int f = 0; f < mesh.num_faces(); ++f) {
    const std::array<int, 3>& face = mesh.faces[std::size_t(f)];
    Eigen::Vector3d lo = mesh.vertices[std::size_t(face[0])], hi = lo;
    for (int k = 1; k < 3; ++k) {
      lo = lo.cwiseMin(mesh.vertices[std::size_t(face[std::size_t(k)])]);
      hi = hi.cwiseMax(mesh.vertices[std::size_t(face[std::size_t(k)])]);
    }
    const Eigen::Vector3i a = CellOf(lo, cell_), b = CellOf(hi, cell_);
    for (int z = a.z(); z <= b.z(); ++z) {
      for (int y = a.y(); y <= b.y(); ++y) {
        for (int x = a.x(); x <= b.x(); ++x) keyed.push_back({PackCell(x, y, z), f});
      }
    }
  }
  buckets_ = CellBuckets(std::move(keyed));
}

bool ClosestPointGrid::Closest(const Eigen::Vector3d& p, double max_distance, MeshPoint* out) const {
  const Eigen::Vector3i c = CellOf(p, cell_);
  // Distance from p to the nearest face of its own cell: everything outside
  // the cube of rings 0..r lies at least r * cell + inside away.
  const Eigen::Vector3d lo = c.cast<double>() * cell_;
  const double inside = std::min({p.x() - lo.x(), p.y() - lo.y(), p.z() - lo.z(), lo.x() + cell_ - p.x(),
                                  lo.y() + cell_ - p.y(), lo.z() + cell_ - p.z()});
  double best = max_distance;
  bool found = false;
  const int max_ring = int(std::ceil(max_distance / cell_));
  for (int ring = 0; ring <= max_ring; ++ring) {
    for (int z = -ring; z <= ring; ++z) {
      for (int y = -ring; y <= ring; ++y) {
        for (int x = -ring; x <= ring; ++x) {
          if (std::max({std::abs(x), std::abs(y), std::abs(z)}) != ring) continue;  // the shell only
          const auto [first, last] = buckets_.Slots(PackCell(c.x() + x, c.y() + y, c.z() + z));
          for (std::int32_t slot = first; slot < last; ++slot) {
            const int f = buckets_.entry(slot);
            const std::array<int, 3>& t = mesh_.faces[std::size_t(f)];
            const Eigen::Vector3d q = ClosestPointOnTriangle(p, mesh_.vertices[std::size_t(t[0])],
                                                             mesh_.vertices[std::size_t(t[1])],
                                                             mesh_.vertices[std::size_t(t[2])]);
            const double d = (q - p).norm();
            if (d < best || (d == best && found && f < out->face)) {
              best = d;
              found = true;
              out->point = q;
              out->face = f;
              out->distance = d;
            }
          }
        }
      }
    }
    // Strictly closer than anything unvisited: an equally close face of a
    // lower index cannot be left out.
    if (found && best < double(ring) * cell_ + inside) break;
  }
  return found;
}

double ClosestPointGrid::Distance(const Eigen::Vector3d& p, double max_distance) const {
  MeshPoint m;
  return Closest(p, max_distance, &m) ? m.distance : max_distance;
}

}  // namespace polescan
