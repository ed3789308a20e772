#include "polescan/fit/scan_frame.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <vector>

#include <Eigen/Core>
#include <fmt/format.h>

#include "polescan/geometry/principal_axis.h"
#include "polescan/util/error.h"

namespace polescan {
namespace {

// Connected groups (8-neighbour cells of `cell` mm) of horizontal points;
// returns each group's point count, largest first.
std::vector<int> HorizontalGroups(const std::vector<Eigen::Vector2d>& points, double cell) {
  std::map<std::pair<int, int>, int> count;
  for (const Eigen::Vector2d& p : points) ++count[{int(std::floor(p.x() / cell)), int(std::floor(p.y() / cell))}];
  std::map<std::pair<int, int>, int> group;
  std::vector<int> sizes;
  for (const auto& [c, n] : count) {
    if (group.count(c)) continue;
    const int g = int(sizes.size());
    sizes.push_back(0);
    std::vector<std::pair<int, int>> stack = {c};
    group[c] = g;
    while (!stack.empty()) {
      const auto [x, y] = stack.back();
      stack.pop_back();
      sizes[std::size_t(g)] += count.at({x, y});
      for (int dx = -1; dx <= 1; ++dx) {
        for (int dy = -1; dy <= 1; ++dy) {
          const std::pair<int, int> next{x + dx, y + dy};
          if (count.count(next) && !group.count(next)) {
            group[next] = g;
            stack.push_back(next);
          }
        }
      }
    }
  }
  std::sort(sizes.rbegin(), sizes.rend());
  return sizes;
}

std::vector<Eigen::Vector2d> Band(const PointCloud& cloud, double z0, double z1) {
  std::vector<Eigen::Vector2d> out;
  for (const Eigen::Vector3f& p : cloud.positions) {
    if (p.z() >= z0 && p.z() < z1) out.emplace_back(p.x(), p.y());
  }
  return out;
}

}  // namespace

ScanFrame FindScanFrame(const PointCloud& cloud, const std::string& what) {
  if (cloud.empty()) throw InputError(what + ": no points");
  std::vector<float> z;
  z.reserve(cloud.size());
  for (const Eigen::Vector3f& p : cloud.positions) z.push_back(p.z());
  std::sort(z.begin(), z.end());
  const double low = z[std::size_t(0.001 * double(z.size() - 1))];
  const double top = z[std::size_t(0.99995 * double(z.size() - 1))];
  if (low > 60) {
    throw InputError(what + fmt::format(": the lowest points lie {:.0f} mm above the floor: the scan misses the feet", low));
  }
  ScanFrame frame;
  frame.stature_mm = top;
  if (top < 900 || top > 2300) {
    throw InputError(what + fmt::format(": {:.0f} mm tall, not a standing adult (900-2300 mm)", top));
  }
  // Legs: separate columns of points at 30 % of the height, each at least 5 % of the band.
  const std::vector<Eigen::Vector2d> thighs = Band(cloud, 0.29 * top, 0.31 * top);
  int legs = 0;
  for (int n : HorizontalGroups(thighs, 20.0)) legs += n >= 0.05 * double(thighs.size()) ? 1 : 0;
  frame.legs = legs;
  if (legs != 2) {
    throw InputError(what + fmt::format(": {} column{} at 30 % of its height where a standing person has 2 legs ({})",
                                        legs, legs == 1 ? "" : "s", legs < 2 ? "not a person?" : "more than one person?"));
  }
  // The lateral axis: the widest horizontal direction of the shoulders.
  const std::vector<Eigen::Vector2d> shoulders = Band(cloud, 0.78 * top, 0.82 * top);
  const std::vector<Eigen::Vector2d> trunk = Band(cloud, 0.60 * top, 0.70 * top);
  if (shoulders.size() < 50 || trunk.size() < 50) throw InputError(what + ": too few points at the shoulders or trunk");
  const Eigen::Vector2d lateral = FindPrincipalAxis(shoulders).direction;
  Eigen::Vector2d forward(-lateral.y(), lateral.x());
  // Front or back: the feet reach forwards of the shins.
  const std::vector<Eigen::Vector2d> feet = Band(cloud, -1e9, 30.0), shins = Band(cloud, 150.0, 300.0);
  if (feet.empty() || shins.empty()) throw InputError(what + ": no feet or shins to tell front from back");
  Eigen::Vector2d feet_mean = Eigen::Vector2d::Zero(), shin_mean = Eigen::Vector2d::Zero();
  for (const Eigen::Vector2d& p : feet) feet_mean += p;
  for (const Eigen::Vector2d& p : shins) shin_mean += p;
  feet_mean /= double(feet.size());
  shin_mean /= double(shins.size());
  if ((feet_mean - shin_mean).dot(forward) < 0) forward = -forward;
  frame.forward = Eigen::Vector3d(forward.x(), forward.y(), 0);
  frame.left = Eigen::Vector3d::UnitZ().cross(frame.forward);
  Eigen::Vector2d centre = Eigen::Vector2d::Zero();
  for (const Eigen::Vector2d& p : trunk) centre += p;
  centre /= double(trunk.size());
  frame.trunk_centre = Eigen::Vector3d(centre.x(), centre.y(), 0);
  return frame;
}

}  // namespace polescan
