// Points hashed on a uniform grid: the neighbours of a position within a
// radius, without a tree. Deterministic: cells are visited in z, y, x order
// and a cell's points in the order they were added.
//
//   PointGrid grid(2.0);
//   for (std::size_t i = 0; i < points.size(); ++i) grid.Add(points[i], int(i));
//   grid.ForEachNear(q, 2.0, [&](int i) { ... });
#pragma once

#include <cmath>
#include <cstdint>
#include <unordered_map>
#include <vector>

#include <Eigen/Core>

namespace polescan {

// A 64-bit key of a grid cell (21 bits per axis: +-10^6 cells).
inline std::int64_t GridCellKey(const Eigen::Vector3i& c) {
  return (std::int64_t(c.x() + (1 << 20)) << 42) | (std::int64_t(c.y() + (1 << 20)) << 21) | std::int64_t(c.z() + (1 << 20));
}

class PointGrid {
 public:
  explicit PointGrid(double cell_mm) : inverse_(1.0 / cell_mm) {}
  Eigen::Vector3i Cell(const Eigen::Vector3f& p) const {
    return Eigen::Vector3i(int(std::floor(p.x() * inverse_)), int(std::floor(p.y() * inverse_)),
                           int(std::floor(p.z() * inverse_)));
  }
  void Add(const Eigen::Vector3f& p, int index) { cells_[GridCellKey(Cell(p))].push_back(index); }
  // Calls f(index) for every point in the cells that can hold points within
  // `radius` of p (the cube of ceil(radius / cell) cells around p's cell);
  // f tests the distance itself.
  template <typename F>
  void ForEachNear(const Eigen::Vector3f& p, double radius, F f) const {
    const Eigen::Vector3i c = Cell(p);
    const int reach = int(std::ceil(radius * inverse_));
    for (int dz = -reach; dz <= reach; ++dz) {
      for (int dy = -reach; dy <= reach; ++dy) {
        for (int dx = -reach; dx <= reach; ++dx) {
          const auto it = cells_.find(GridCellKey(c + Eigen::Vector3i(dx, dy, dz)));
          if (it == cells_.end()) continue;
          for (int i : it->second) f(i);
        }
      }
    }
  }

 private:
  double inverse_;
  std::unordered_map<std::int64_t, std::vector<int>> cells_;
};

}  // namespace polescan
