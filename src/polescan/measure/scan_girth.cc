#include "polescan/measure/scan_girth.h"

#include <algorithm>
#include <cmath>

namespace polescan {

ScanGirth GirthOnScan(const Girth& on_fit, const PointCloud& scan, const ScanGirthOptions& options) {
  const Plane& plane = on_fit.plane;
  const double radius_sq = options.radius_mm * options.radius_mm;
  // Per point of the fit's section: the scan points in the band near it.
  std::vector<Eigen::Vector2d> sum(on_fit.kept.size(), Eigen::Vector2d::Zero());
  std::vector<int> count(on_fit.kept.size(), 0);
  for (const Eigen::Vector3f& pf : scan.positions) {
    const Eigen::Vector3d p = pf.cast<double>();
    if (std::abs(plane.SignedDistance(p)) > options.band_mm) continue;
    const Eigen::Vector2d q = plane.ToPlane(p);
    for (std::size_t i = 0; i < on_fit.kept.size(); ++i) {
      if ((on_fit.kept[i] - q).squaredNorm() <= radius_sq) {
        sum[i] += q;
        ++count[i];
      }
    }
  }
  ScanGirth out;
  std::vector<Eigen::Vector2d> points;
  std::vector<char> from_scan;
  for (std::size_t i = 0; i < on_fit.kept.size(); ++i) {
    const bool scanned = count[i] >= options.min_points;
    points.push_back(scanned ? Eigen::Vector2d(sum[i] / count[i]) : on_fit.kept[i]);
    from_scan.push_back(scanned ? 1 : 0);
    out.scan_points += scanned ? 1 : 0;
  }
  out.fit_points = int(points.size()) - out.scan_points;
  if (points.size() < 3) return out;
  std::vector<Eigen::Vector2d> hull = ConvexHull(points);
  out.girth_mm = ClosedPolylineLength(hull);
  // Which hull corners came from the scan (the hull's points are input points).
  auto scanned_at = [&](const Eigen::Vector2d& h) {
    for (std::size_t i = 0; i < points.size(); ++i) {
      if (points[i] == h) return from_scan[i] != 0;
    }
    return false;
  };
  double on_scan = 0;
  for (std::size_t i = 0; i < hull.size(); ++i) {
    const Eigen::Vector2d& a = hull[i];
    const Eigen::Vector2d& b = hull[(i + 1) % hull.size()];
    if (scanned_at(a) && scanned_at(b)) on_scan += (b - a).norm();
  }
  out.scan_fraction = out.girth_mm > 0 ? on_scan / out.girth_mm : 0;
  return out;
}

}  // namespace polescan
