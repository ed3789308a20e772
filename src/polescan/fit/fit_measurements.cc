#include "polescan/fit/fit_measurements.h"

#include <algorithm>
#include <cmath>
#include <optional>

#include "polescan/fit/body_template.h"
#include "polescan/util/error.h"

namespace polescan {

namespace {

constexpr double kTapeBandMm = 1.5, kTapeRadiusMm = 4;
constexpr int kTapeMinPoints = 3;

}  // namespace

ScanMeasurement TapeOnScan(const std::string& key, const Girth& on_fit, const PointCloud& scan) {
  ScanMeasurement out;
  out.key = key;
  out.value_mm = out.fit_mm = on_fit.girth_mm;
  out.source = "fit";
  const Plane& plane = on_fit.plane;
  const double radius_sq = kTapeRadiusMm * kTapeRadiusMm;
  // Per point of the fit's section: the scan points in the band near it.
  std::vector<Eigen::Vector2d> sum(on_fit.kept.size(), Eigen::Vector2d::Zero());
  std::vector<int> count(on_fit.kept.size(), 0);
  for (const Eigen::Vector3f& pf : scan.positions) {
    const Eigen::Vector3d p = pf.cast<double>();
    if (std::abs(plane.SignedDistance(p)) > kTapeBandMm) continue;
    const Eigen::Vector2d q = plane.ToPlane(p);
    for (std::size_t i = 0; i < on_fit.kept.size(); ++i) {
      if ((on_fit.kept[i] - q).squaredNorm() <= radius_sq) {
        sum[i] += q;
        ++count[i];
      }
    }
  }
  std::vector<Eigen::Vector2d> points;
  std::vector<char> from_scan;
  int scan_points = 0;
  for (std::size_t i = 0; i < on_fit.kept.size(); ++i) {
    const bool scanned = count[i] >= kTapeMinPoints;
    points.push_back(scanned ? Eigen::Vector2d(sum[i] / count[i]) : on_fit.kept[i]);
    from_scan.push_back(scanned ? 1 : 0);
    scan_points += scanned ? 1 : 0;
  }
  if (scan_points == 0 || points.size() < 3) return out;
  std::vector<Eigen::Vector2d> hull = ConvexHull(points);
  const double girth = ClosedPolylineLength(hull);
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
  out.value_mm = girth;
  out.scan_fraction = girth > 0 ? on_scan / girth : 0;
  out.source = scan_points < int(points.size()) ? "scan+fit" : "scan";
  return out;
}

void AddWomansLandmarks(const TriangleMesh& fit, Landmarks* landmarks) {
  if (fit.vertex_curves.size() != fit.vertices.size()) throw InputError("fit: curves: missing (not a fitted template)");
  const Eigen::Vector3d left_axis = (RequireLandmark(*landmarks, kLandmarkAcromionLeft) -
                                     RequireLandmark(*landmarks, kLandmarkAcromionRight)).normalized();
  const Eigen::Vector3d forward = left_axis.cross(Eigen::Vector3d::UnitZ()) * -1.0;
  const Eigen::Vector3d mid = RequireLandmark(*landmarks, kLandmarkCrotch);
  std::optional<Eigen::Vector3d> best[2];
  for (int v = 0; v < fit.num_vertices(); ++v) {
    if (!(fit.vertex_curves[std::size_t(v)] >> kCurveUnderBust & 1u)) continue;
    const Eigen::Vector3d& p = fit.vertices[std::size_t(v)];
    const int side = (p - mid).dot(left_axis) > 0 ? 0 : 1;
    // In front of the chest point's side: the most forward point at least 40 mm off the midline.
    if (std::abs((p - mid).dot(left_axis)) < 40) continue;
    if (!best[side] || p.dot(forward) > best[side]->dot(forward)) best[side] = p;
  }
  if (!best[0] || !best[1]) throw InputError("fit: curve under_bust: no front points on both sides");
  (*landmarks)[kLandmarkInframammaryFoldLeft] = *best[0];
  (*landmarks)[kLandmarkInframammaryFoldRight] = *best[1];
  for (const char* side : {"left", "right"}) {
    const auto bust = landmarks->find(std::string("bust_point_") + side);
    if (bust != landmarks->end()) (*landmarks)[std::string("chest_point_") + side] = bust->second;
  }
}

std::vector<ScanMeasurement> MeasureFittedScan(const TriangleMesh& fit, const Landmarks& landmarks,
                                               const PointCloud& scan, Sex sex) {
  const BodyMeasurements on_fit = MeasureBody(fit, landmarks, BodyMeasurementKeys(sex));
  std::vector<ScanMeasurement> out;
  for (const std::string& key : BodyMeasurementKeys(sex)) {
    const auto girth = on_fit.girths.find(key);
    if (girth != on_fit.girths.end()) {
      out.push_back(TapeOnScan(key, girth->second, scan));
      continue;
    }
    ScanMeasurement m;
    m.key = key;
    m.value_mm = m.fit_mm = on_fit.values_mm.at(key);
    m.source = "fit";
    if (key == kStature) {
      // The scan's highest point when the scan reaches as high as the fit.
      double top = -1e300;
      for (const Eigen::Vector3f& p : scan.positions) top = std::max(top, double(p.z()));
      if (top >= m.value_mm - 2.0) {
        m.value_mm = top;
        m.source = "scan";
        m.scan_fraction = 1;
      }
    }
    out.push_back(m);
  }
  return out;
}

}  // namespace polescan
