#include "polescan/measure/scan_girth.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace polescan {

ScanGirth GirthOnScan(const Girth& on_fit, const PointCloud& scan, const ScanGirthOptions& options) {
  const Plane& plane = on_fit.plane;
  const double reach_sq = options.reach_mm * options.reach_mm, gap_sq = options.gap_mm * options.gap_mm;
  // Scan points in the band near the fit's section; per fit point, whether a scan point is near.
  std::vector<Eigen::Vector2d> taken;
  std::vector<char> covered(on_fit.kept.size(), 0);
  for (const Eigen::Vector3f& pf : scan.positions) {
    const Eigen::Vector3d p = pf.cast<double>();
    if (std::abs(plane.SignedDistance(p)) > options.band_mm) continue;
    const Eigen::Vector2d q = plane.ToPlane(p);
    double best = std::numeric_limits<double>::infinity();
    for (std::size_t i = 0; i < on_fit.kept.size(); ++i) {
      const double d = (on_fit.kept[i] - q).squaredNorm();
      best = std::min(best, d);
      if (d <= gap_sq) covered[i] = 1;
    }
    if (best <= reach_sq) taken.push_back(q);
  }
  ScanGirth out;
  out.scan_points = int(taken.size());
  std::vector<Eigen::Vector2d> points = taken;
  for (std::size_t i = 0; i < on_fit.kept.size(); ++i) {
    if (!covered[i]) points.push_back(on_fit.kept[i]);
  }
  out.fit_points = int(points.size() - taken.size());
  if (points.size() < 3) return out;
  const std::vector<Eigen::Vector2d> hull = ConvexHull(points);
  out.girth_mm = ClosedPolylineLength(hull);
  // The hull's points are input points; those among the scan's mark its scan stretches.
  auto is_scan = [&](const Eigen::Vector2d& h) {
    return std::find(taken.begin(), taken.end(), h) != taken.end();
  };
  double on_scan = 0;
  for (std::size_t i = 0; i < hull.size(); ++i) {
    const Eigen::Vector2d& a = hull[i];
    const Eigen::Vector2d& b = hull[(i + 1) % hull.size()];
    if (is_scan(a) && is_scan(b)) on_scan += (b - a).norm();
  }
  out.scan_fraction = out.girth_mm > 0 ? on_scan / out.girth_mm : 0;
  return out;
}

}  // namespace polescan
