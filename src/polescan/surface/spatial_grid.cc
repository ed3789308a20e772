#include "polescan/surface/spatial_grid.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

#include "polescan/util/error.h"

namespace polescan {
namespace {

constexpr int kBits = 21;
constexpr std::int64_t kOffset = std::int64_t(1) << (kBits - 1);

Eigen::Vector3i CellOf(const Eigen::Vector3d& p, double cell) {
  return Eigen::Vector3i(int(std::floor(p.x() / cell)), int(std::floor(p.y() / cell)), int(std::floor(p.z() / cell)));
}

double PointSegmentDistanceSquared(const Eigen::Vector3d& p, const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  const Eigen::Vector3d ab = b - a;
  const double length2 = ab.squaredNorm();
  const double t = length2 > 0 ? std::clamp((p - a).dot(ab) / length2, 0.0, 1.0) : 0.0;
  return (a + t * ab - p).squaredNorm();
}

}  // namespace

std::uint64_t PackCell(std::int64_t i, std::int64_t j, std::int64_t k) {
  if (std::abs(i) >= kOffset || std::abs(j) >= kOffset || std::abs(k) >= kOffset) {
    throw InputError("spatial grid: coordinates too large for the cell size");
  }
  return (std::uint64_t(i + kOffset) << (2 * kBits)) | (std::uint64_t(j + kOffset) << kBits) | std::uint64_t(k + kOffset);
}

CellMap::CellMap(std::size_t expected) {
  std::size_t n = 64;
  while (n < 2 * expected) n <<= 1;
  keys_.assign(n, ~std::uint64_t(0));
  values_.assign(n, -1);
  mask_ = n - 1;
}

std::size_t CellMap::Slot(std::uint64_t key) const {
  std::uint64_t z = key + 0x9e3779b97f4a7c15ULL;  // SplitMix64 finaliser
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return std::size_t(z ^ (z >> 31)) & mask_;
}

std::int32_t CellMap::Insert(std::uint64_t key, std::int32_t value) {
  if (2 * (size_ + 1) > keys_.size()) Grow();
  std::size_t slot = Slot(key);
  while (keys_[slot] != ~std::uint64_t(0)) {
    if (keys_[slot] == key) return values_[slot];
    slot = (slot + 1) & mask_;
  }
  keys_[slot] = key;
  values_[slot] = value;
  ++size_;
  return value;
}

std::int32_t CellMap::Find(std::uint64_t key) const {
  std::size_t slot = Slot(key);
  while (keys_[slot] != ~std::uint64_t(0)) {
    if (keys_[slot] == key) return values_[slot];
    slot = (slot + 1) & mask_;
  }
  return -1;
}

void CellMap::Grow() {
  std::vector<std::uint64_t> keys = std::move(keys_);
  std::vector<std::int32_t> values = std::move(values_);
  keys_.assign(keys.size() * 2, ~std::uint64_t(0));
  values_.assign(keys.size() * 2, -1);
  mask_ = keys_.size() - 1;
  size_ = 0;
  for (std::size_t s = 0; s < keys.size(); ++s) {
    if (keys[s] != ~std::uint64_t(0)) Insert(keys[s], values[s]);
  }
}

NearestPointGrid::NearestPointGrid(const std::vector<Eigen::Vector3f>& points, double cell_mm) : cell_(cell_mm) {
  std::vector<std::pair<std::uint64_t, std::int32_t>> keyed(points.size());
  for (std::size_t n = 0; n < points.size(); ++n) {
    const Eigen::Vector3i c = CellOf(points[n].cast<double>(), cell_);
    keyed[n] = {PackCell(c.x(), c.y(), c.z()), std::int32_t(n)};
  }
  std::sort(keyed.begin(), keyed.end());
  cells_ = CellMap(points.size() / 2 + 16);
  sorted_.reserve(points.size());
  for (std::size_t n = 0; n < keyed.size(); ++n) {
    if (n == 0 || keyed[n].first != keyed[n - 1].first) {
      cells_.Insert(keyed[n].first, std::int32_t(begin_.size()));
      begin_.push_back(std::int32_t(n));
    }
    sorted_.push_back(points[std::size_t(keyed[n].second)]);
  }
  begin_.push_back(std::int32_t(keyed.size()));
}

double NearestPointGrid::Nearest(const Eigen::Vector3d& query, double reach_mm) const {
  const int reach = std::max(1, int(std::ceil(reach_mm / cell_)));
  const Eigen::Vector3i c = CellOf(query, cell_);
  const Eigen::Vector3f q = query.cast<float>();
  float best = std::numeric_limits<float>::infinity();
  for (int dk = -reach; dk <= reach; ++dk)
    for (int dj = -reach; dj <= reach; ++dj)
      for (int di = -reach; di <= reach; ++di) {
        const std::int32_t cell = cells_.Find(PackCell(c.x() + di, c.y() + dj, c.z() + dk));
        if (cell < 0) continue;
        for (std::int32_t n = begin_[std::size_t(cell)]; n < begin_[std::size_t(cell) + 1]; ++n) {
          best = std::min(best, (sorted_[std::size_t(n)] - q).squaredNorm());
        }
      }
  const double distance = std::sqrt(double(best));
  return distance <= reach_mm ? distance : std::numeric_limits<double>::infinity();
}

TriangleGrid::TriangleGrid(const TriangleMesh& mesh, double cell_mm) : mesh_(mesh), cell_(cell_mm) {
  std::vector<std::pair<std::uint64_t, std::int32_t>> keyed;
  keyed.reserve(std::size_t(mesh.num_faces()) * 2);
  for (int f = 0; f < mesh.num_faces(); ++f) {
    const auto& face = mesh.faces[std::size_t(f)];
    Eigen::Vector3d lo = mesh.vertices[std::size_t(face[0])], hi = lo;
    for (int k = 1; k < 3; ++k) {
      lo = lo.cwiseMin(mesh.vertices[std::size_t(face[k])]);
      hi = hi.cwiseMax(mesh.vertices[std::size_t(face[k])]);
    }
    const Eigen::Vector3i a = CellOf(lo, cell_), b = CellOf(hi, cell_);
    for (int k = a.z(); k <= b.z(); ++k)
      for (int j = a.y(); j <= b.y(); ++j)
        for (int i = a.x(); i <= b.x(); ++i) keyed.push_back({PackCell(i, j, k), f});
  }
  std::sort(keyed.begin(), keyed.end());
  cells_ = CellMap(keyed.size() / 2 + 16);
  faces_.reserve(keyed.size());
  for (std::size_t n = 0; n < keyed.size(); ++n) {
    if (n == 0 || keyed[n].first != keyed[n - 1].first) {
      cells_.Insert(keyed[n].first, std::int32_t(begin_.size()));
      begin_.push_back(std::int32_t(n));
    }
    faces_.push_back(keyed[n].second);
  }
  begin_.push_back(std::int32_t(keyed.size()));
}

double TriangleGrid::Distance(const Eigen::Vector3d& query, double max_mm) const {
  // Rings of cells at growing Chebyshev distance r: once the best distance is
  // at most r cells, no face in a farther cell can be closer.
  const Eigen::Vector3i c = CellOf(query, cell_);
  const int max_ring = int(std::ceil(max_mm / cell_)) + 1;
  double best = max_mm;
  for (int r = 0; r <= max_ring; ++r) {
    for (int dk = -r; dk <= r; ++dk)
      for (int dj = -r; dj <= r; ++dj)
        for (int di = -r; di <= r; ++di) {
          if (std::max({std::abs(di), std::abs(dj), std::abs(dk)}) != r) continue;
          const std::int32_t cell = cells_.Find(PackCell(c.x() + di, c.y() + dj, c.z() + dk));
          if (cell < 0) continue;
          for (std::int32_t n = begin_[std::size_t(cell)]; n < begin_[std::size_t(cell) + 1]; ++n) {
            const auto& face = mesh_.faces[std::size_t(faces_[std::size_t(n)])];
            best = std::min(best, PointTriangleDistance(query, mesh_.vertices[std::size_t(face[0])],
                                                        mesh_.vertices[std::size_t(face[1])],
                                                        mesh_.vertices[std::size_t(face[2])]));
          }
        }
    // Everything unvisited lies outside the cube of rings 0..r around the query's cell.
    Eigen::Vector3d lo = c.cast<double>() * cell_;
    const double inside = std::min({query.x() - lo.x(), query.y() - lo.y(), query.z() - lo.z(),
                                    lo.x() + cell_ - query.x(), lo.y() + cell_ - query.y(), lo.z() + cell_ - query.z()});
    if (best <= double(r) * cell_ + inside) break;
  }
  return best;
}

double PointTriangleDistance(const Eigen::Vector3d& p, const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                             const Eigen::Vector3d& c) {
  // Inside the prism over the triangle the plane distance holds; elsewhere
  // the closest point lies on an edge.
  const Eigen::Vector3d normal = (b - a).cross(c - a);
  const double area2 = normal.squaredNorm();
  if (area2 > 0) {
    const Eigen::Vector3d ap = p - a;
    const Eigen::Vector3d in_plane = ap - normal * (ap.dot(normal) / area2);
    // Barycentric coordinates of the projection.
    const double u = (b - a).cross(in_plane).dot(normal) / area2;   // weight of c
    const double v = in_plane.cross(c - a).dot(normal) / area2;     // weight of b
    if (u >= 0 && v >= 0 && u + v <= 1) return std::abs(ap.dot(normal)) / std::sqrt(area2);
  }
  return std::sqrt(std::min({PointSegmentDistanceSquared(p, a, b), PointSegmentDistanceSquared(p, b, c),
                             PointSegmentDistanceSquared(p, c, a)}));
}

}  // namespace polescan
