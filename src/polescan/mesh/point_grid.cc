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
  std::vector<std::pair<std::uint64_t, std::int32_t>> keyed(indices.size());
  for (std::size_t n = 0; n < indices.size(); ++n) {
    keyed[n] = {PackCell(Cell(points[std::size_t(indices[n])].cast<double>())), std::int32_t(indices[n])};
  }
  buckets_ = CellBuckets(std::move(keyed));
  position_.resize(buckets_.size());
  for (std::size_t slot = 0; slot < position_.size(); ++slot) {
    position_[slot] = points[std::size_t(buckets_.entry(std::int32_t(slot)))];
  }
}

double PointGrid::NearestDistance(const Eigen::Vector3d& query, double reach_mm) const {
  const int reach = std::max(1, int(std::ceil(reach_mm / cell_)));
  const Eigen::Vector3f q = query.cast<float>();
  float best = std::numeric_limits<float>::infinity();
  ForEachSlot(Cell(query), reach,
              [&](std::int32_t slot) { best = std::min(best, (position_[std::size_t(slot)] - q).squaredNorm()); });
  const double distance = std::sqrt(double(best));
  return distance <= reach_mm ? distance : std::numeric_limits<double>::infinity();
}

int PointGrid::Nearest(const Eigen::Vector3d& query, double reach_mm, double* distance) const {
  const Eigen::Vector3f q = query.cast<float>();
  const Eigen::Vector3i centre = Cell(query);
  const int max_reach = std::max(1, int(std::ceil(reach_mm / cell_)));
  float best = std::numeric_limits<float>::infinity();
  int best_index = -1;
  // A point found within `reach` cells is the nearest once its distance is at
  // most reach * cell: every point nearer lies within the cube searched.
  for (int reach = 1;; reach = std::min(2 * reach, max_reach)) {
    ForEachSlot(centre, reach, [&](std::int32_t slot) {
      const float d = (position_[std::size_t(slot)] - q).squaredNorm();
      const int index = int(buckets_.entry(slot));
      if (d < best || (d == best && index < best_index)) {
        best = d;
        best_index = index;
      }
    });
    if ((best_index >= 0 && std::sqrt(double(best)) <= reach * cell_) || reach == max_reach) break;
  }
  const double found = std::sqrt(double(best));
  if (best_index < 0 || found > reach_mm) return -1;
  if (distance) *distance = found;
  return best_index;
}

}  // namespace polescan
