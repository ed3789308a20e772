// Points hashed on a uniform grid: the neighbours of a position within a
// radius, and the distance to the nearest point, without a tree. The one point
// grid of the project (fusion, cloud truth, sway, Poisson trimming, surface
// accuracy). Deterministic: ForEachNear visits cells in z, y, x order and a
// cell's points in ascending index. Thread-safe after construction.
//
//   const PointGrid grid(cloud.positions, 2.0);
//   grid.ForEachNear(q, 2.0, [&](int i) { ... });        // f tests the distance itself
//   const double d = grid.NearestDistance(v, 4.0);       // +infinity beyond 4 mm
#pragma once

#include <cmath>
#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "polescan/mesh/cell_map.h"

namespace polescan {

class PointGrid {
 public:
  // A grid over every point; a point's index is its position in `points`.
  PointGrid(const std::vector<Eigen::Vector3f>& points, double cell_mm);
  // A grid over the points `indices` names (indices into `points`).
  PointGrid(const std::vector<Eigen::Vector3f>& points, const std::vector<int>& indices, double cell_mm);

  // The cell of p: floor(p / cell) per axis, computed as p * (1 / cell).
  Eigen::Vector3i Cell(const Eigen::Vector3d& p) const {
    return Eigen::Vector3i(int(std::floor(p.x() * inverse_)), int(std::floor(p.y() * inverse_)),
                           int(std::floor(p.z() * inverse_)));
  }

  // Calls f(index) for every point in the cells that can hold points within
  // `radius` of p (the cube of ceil(radius / cell) cells around p's cell).
  template <typename F>
  void ForEachNear(const Eigen::Vector3f& p, double radius, F f) const {
    ForEachSlot(Cell(p.cast<double>()), int(std::ceil(radius * inverse_)),
                [&](std::int32_t slot) { f(int(buckets_.entry(slot))); });
  }

  // Distance to the nearest point (computed in float), searching the cells
  // within max(1, ceil(reach_mm / cell)); +infinity when none is within reach_mm.
  double NearestDistance(const Eigen::Vector3d& query, double reach_mm) const;
  // The index of the nearest point within reach_mm (-1 when none), searching
  // shells of growing size: cost grows with the distance found, not with
  // reach_mm. Of equally near points the lowest index wins. *distance (when
  // given) receives its distance (computed in float).
  int Nearest(const Eigen::Vector3d& query, double reach_mm, double* distance = nullptr) const;

 private:
  void Build(const std::vector<Eigen::Vector3f>& points, const std::vector<int>& indices);
  // Calls f(slot) for the slots of the cube of cells within `reach` cells of
  // cell c, cells in z, y, x order.
  template <typename F>
  void ForEachSlot(const Eigen::Vector3i& c, int reach, F f) const {
    for (int dz = -reach; dz <= reach; ++dz) {
      for (int dy = -reach; dy <= reach; ++dy) {
        for (int dx = -reach; dx <= reach; ++dx) {
          const auto [first, last] = buckets_.Slots(PackCell(c.x() + dx, c.y() + dy, c.z() + dz));
          for (std::int32_t slot = first; slot < last; ++slot) f(slot);
        }
      }
    }
  }

  double cell_, inverse_;
  CellBuckets buckets_;                    // point indices by cell
  std::vector<Eigen::Vector3f> position_;  // per slot: its point
};

}  // namespace polescan
