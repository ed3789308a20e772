#include "polescan/mesh/point_grid.h"

#include <algorithm>
#include <limits>
#include <numeric>
#include <utility>

namespace polescan {

PointGrid::PointGrid(const std::vector<Eigen::Vector3f>& points, double cell_mm)
    : cell_(cell_mm), inverse_(1.0 / cell_mm) {
  std::vector<int> all(points.size());
  std::iota(all.begin(), all.end(), 0);
  Build(points, all);
}

PointGrid::PointGrid(const std::vector<Eigen::Vector3f>& points, const std::vector<int>& indices, double cell_mm)
    : cell_(cell_mm), inverse_(1.0 / cell_mm) {
  Build(points, indices);
}

void PointGrid::Build(const std::vector<Eigen::Vector3f>& points, const std::vector<int>& indices) {
  // Sorting (key, index) pairs groups the points by cell with ascending
  // indices inside each cell, whatever order `indices` came in.
  std::vector<std::pair<std::uint64_t, std::int32_t>> keyed(indices.size());
  for (std::size_t n = 0; n < indices.size(); ++n) {
    keyed[n] = {PackCell(Cell(points[std::size_t(indices[n])].cast<double>())), std::int32_t(indices[n])};
  }
  std::sort(keyed.begin(), keyed.end());
  cells_ = CellMap(keyed.size() / 2 + 16);
  index_.reserve(keyed.size());
  position_.reserve(keyed.size());
  for (std::size_t n = 0; n < keyed.size(); ++n) {
    if (n == 0 || keyed[n].first != keyed[n - 1].first) {
      cells_.Insert(keyed[n].first, std::int32_t(begin_.size()));
      begin_.push_back(std::int32_t(n));
    }
    index_.push_back(keyed[n].second);
    position_.push_back(points[std::size_t(keyed[n].second)]);
  }
  begin_.push_back(std::int32_t(keyed.size()));
}

double PointGrid::NearestDistance(const Eigen::Vector3d& query, double reach_mm) const {
  const int reach = std::max(1, int(std::ceil(reach_mm / cell_)));
  const Eigen::Vector3i c = Cell(query);
  const Eigen::Vector3f q = query.cast<float>();
  float best = std::numeric_limits<float>::infinity();
  for (int dz = -reach; dz <= reach; ++dz) {
    for (int dy = -reach; dy <= reach; ++dy) {
      for (int dx = -reach; dx <= reach; ++dx) {
        const std::int32_t cell = cells_.Find(PackCell(c.x() + dx, c.y() + dy, c.z() + dz));
        if (cell < 0) continue;
        for (std::int32_t n = begin_[std::size_t(cell)]; n < begin_[std::size_t(cell) + 1]; ++n) {
          best = std::min(best, (position_[std::size_t(n)] - q).squaredNorm());
        }
      }
    }
  }
  const double distance = std::sqrt(double(best));
  return distance <= reach_mm ? distance : std::numeric_limits<double>::infinity();
}

}  // namespace polescan
