#include "polescan/measure/landmarks.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>

#include "polescan/measure/slice.h"

namespace polescan {
namespace {

// The contour of a slice with the largest enclosed area (the trunk, in a
// section through the body's middle); -1 when there is none.
int LargestContour(const std::vector<Contour>& contours) {
  int best = -1;
  double best_area = 0;
  for (std::size_t i = 0; i < contours.size(); ++i) {
    const double area = std::abs(contours[i].SignedArea());
    if (area > best_area) {
      best_area = area;
      best = int(i);
    }
  }
  return best;
}

Eigen::Vector2d Centroid(const Contour& c) {
  Eigen::Vector2d sum = Eigen::Vector2d::Zero();
  for (const Eigen::Vector2d& p : c.plane_points) sum += p;
  return sum / double(std::max<std::size_t>(1, c.plane_points.size()));
}

// The crotch and the submental point from the section by the plane y = y0
// (the midline of a body facing +X): the trunk's section runs from the
// crotch, where the legs part, up through the neck into the head.
void FromMidline(const TriangleMesh& mesh, double floor, double stature, double y0, SurfaceLandmarks* out) {
  const std::vector<Contour> section = SliceMesh(mesh, Plane(Eigen::Vector3d(0, y0, 0), Eigen::Vector3d::UnitY()));
  const int trunk = LargestContour(section);
  if (trunk < 0) {
    out->not_found.push_back("crotch and submental: no midline section");
    return;
  }
  const std::vector<Eigen::Vector3d>& points = section[std::size_t(trunk)].points;
  // Crotch: the section's lowest point, between 30% and 60% of the stature
  // (legs that touch below the crotch carry the section down; feet together
  // would carry it to the floor).
  const auto lowest = std::min_element(points.begin(), points.end(),
                                       [](const Eigen::Vector3d& a, const Eigen::Vector3d& b) { return a.z() < b.z(); });
  const double crotch_height = (lowest->z() - floor) / stature;
  if (crotch_height >= 0.30 && crotch_height <= 0.60) {
    // Where the legs part, the section's bottom runs front to back within a
    // few mm of height: the crotch is the middle of that run.
    double x_min = lowest->x(), x_max = lowest->x();
    for (const Eigen::Vector3d& p : points) {
      if (p.z() < lowest->z() + 10) {
        x_min = std::min(x_min, p.x());
        x_max = std::max(x_max, p.x());
      }
    }
    out->crotch = Eigen::Vector3d(0.5 * (x_min + x_max), y0, lowest->z());
  } else {
    out->not_found.push_back("crotch: the midline section reaches down to " +
                             std::to_string(int(std::lround(100 * crotch_height))) +
                             "% of the stature (legs not apart below the crotch?)");
  }
  // Submental: the front profile (the section's largest x per 2 mm of
  // height) from the throat up: its least x between 78% and 90% of the
  // stature is the throat; above it the profile comes forward to the chin's
  // tip, where it stops coming forward. Two fifths of the way up that rise, under the chin.
  std::map<int, double> front;  // 2 mm bin of height -> largest x, along the contour's segments
  for (std::size_t i = 0; i < points.size(); ++i) {
    const Eigen::Vector3d& p = points[i];
    const Eigen::Vector3d& q = points[(i + 1) % points.size()];
    const double lo = std::min(p.z(), q.z()), hi = std::max(p.z(), q.z());
    if ((hi - floor) / stature < 0.76 || (lo - floor) / stature > 0.97) continue;
    for (int bin = int(std::floor(lo / 2)); bin <= int(std::floor(hi / 2)); ++bin) {
      const double z = std::clamp(2.0 * bin + 1, lo, hi);
      const double x = hi > lo ? p.x() + (q.x() - p.x()) * (z - p.z()) / (q.z() - p.z()) : std::max(p.x(), q.x());
      auto [it, inserted] = front.emplace(bin, x);
      if (!inserted) it->second = std::max(it->second, x);
    }
  }
  int throat = std::numeric_limits<int>::min();
  for (const auto& [bin, x] : front) {
    const double h = (2.0 * bin - floor) / stature;
    if (h >= 0.78 && h <= 0.90 && (throat == std::numeric_limits<int>::min() || x < front[throat])) throat = bin;
  }
  if (throat == std::numeric_limits<int>::min()) {
    out->not_found.push_back("submental: no front profile at the neck");
    return;
  }
  int chin = throat;
  for (auto it = front.upper_bound(throat); it != front.end(); ++it) {
    if (it->first > throat + 75) break;               // within 150 mm above the throat
    if (it->second > front[chin]) chin = it->first;
    else if (it->second < front[chin] - 3) break;     // past the chin's tip (the lips and the mouth)
  }
  if (front[chin] < front[throat] + 15) {
    out->not_found.push_back("submental: no chin in front of the throat");
    return;
  }
  const int middle = throat + int(std::lround(0.4 * (chin - throat)));
  auto at = front.lower_bound(middle);
  out->submental = Eigen::Vector3d(at->second, y0, 2.0 * at->first + 1);
}

// The axillae from horizontal slices: going up from the waist, each arm is
// a section of its own beside the trunk's until the armpit, where it joins.
void FromArms(const TriangleMesh& mesh, double floor, double stature, const Eigen::Vector2d& axis, SurfaceLandmarks* out) {
  std::optional<Eigen::Vector3d> last[2];  // per side (+Y, -Y): the gap's middle at the highest level with the arm apart
  bool joined[2] = {false, false};
  for (double h = 0.55; h <= 0.88 && !(joined[0] && joined[1]); h += 0.002) {
    const double z = floor + h * stature;
    const std::vector<Contour> slice = SliceMesh(mesh, Plane::Horizontal(z));
    const int trunk = SelectContour(slice, axis);
    if (trunk < 0) continue;
    const Contour& t = slice[std::size_t(trunk)];
    for (int side = 0; side < 2; ++side) {
      if (joined[side]) continue;
      const double sign = side == 0 ? 1.0 : -1.0;
      // The arm: the section nearest the trunk on this side (its centroid
      // beyond the trunk's), of at least 4 cm^2 (not a finger).
      int arm = -1;
      double arm_gap = 1e300;
      double trunk_edge = -1e300;
      for (const Eigen::Vector2d& p : t.plane_points) trunk_edge = std::max(trunk_edge, sign * p.y());
      for (std::size_t i = 0; i < slice.size(); ++i) {
        if (int(i) == trunk || std::abs(slice[i].SignedArea()) < 400) continue;
        const Eigen::Vector2d c = Centroid(slice[i]);
        if (sign * (c.y() - axis.y()) <= 0) continue;
        double inner = 1e300;
        for (const Eigen::Vector2d& p : slice[i].plane_points) inner = std::min(inner, sign * p.y());
        if (inner - trunk_edge < arm_gap) {
          arm_gap = inner - trunk_edge;
          arm = int(i);
        }
      }
      if (arm >= 0) {
        last[side] = Eigen::Vector3d(axis.x(), sign * (trunk_edge + 0.5 * std::max(0.0, arm_gap)), z);
        // The gap's middle in x: where the arm's inner side faces the trunk.
        double x = 0;
        int n = 0;
        for (const Eigen::Vector2d& p : slice[std::size_t(arm)].plane_points) {
          x += p.x();
          ++n;
        }
        last[side]->x() = x / std::max(1, n);
      } else if (last[side]) {
        joined[side] = true;
      }
    }
  }
  for (int side = 0; side < 2; ++side) {
    if (joined[side] && last[side]) {
      (side == 0 ? out->axilla_left : out->axilla_right) = last[side];
    } else {
      out->not_found.push_back(std::string(side == 0 ? "axilla_left" : "axilla_right") +
                               (last[side] ? ": the arm never joins the trunk below 88% of the stature"
                                           : ": no arm apart from the trunk above 55% of the stature"));
    }
  }
}

}  // namespace

SurfaceLandmarks FindSurfaceLandmarks(const TriangleMesh& standing) {
  SurfaceLandmarks out;
  if (standing.vertices.empty() || standing.faces.empty()) {
    out.not_found.push_back("no surface");
    return out;
  }
  const Eigen::Vector3d lo = standing.Min(), hi = standing.Max();
  out.stature_mm = hi.z() - lo.z();
  // The trunk's axis: the middle of the section at 60% of the stature (the
  // chest, below the armpits; hands hang lower).
  const std::vector<Contour> chest = SliceMesh(standing, Plane::Horizontal(lo.z() + 0.60 * out.stature_mm));
  const int trunk = LargestContour(chest);
  if (trunk < 0) {
    out.not_found.push_back("no trunk section at 60% of the stature");
    return out;
  }
  const Eigen::Vector2d axis = Centroid(chest[std::size_t(trunk)]);
  FromMidline(standing, lo.z(), out.stature_mm, axis.y(), &out);
  FromArms(standing, lo.z(), out.stature_mm, axis, &out);
  return out;
}

std::vector<std::uint8_t> ZonesAroundLandmarks(const TriangleMesh& mesh, const SurfaceLandmarks& l) {
  if (!l.submental || !l.axilla_left || !l.axilla_right || !l.crotch) return {};
  std::vector<std::uint8_t> zones(mesh.vertices.size(), 0);
  for (std::size_t i = 0; i < mesh.vertices.size(); ++i) {
    const Eigen::Vector3d& v = mesh.vertices[i];
    std::uint8_t zone = 0;
    if ((v - *l.submental).norm() < kSubmentalRadiusMm) zone |= kLandmarkZoneSubmental;
    if ((v - *l.axilla_left).norm() < kAxillaryRadiusMm || (v - *l.axilla_right).norm() < kAxillaryRadiusMm) {
      zone |= kLandmarkZoneAxillary;
    }
    if ((v - *l.crotch).norm() < kGroinRadiusMm) zone |= kLandmarkZoneGroin;
    zones[i] = zone;
  }
  return zones;
}

}  // namespace polescan
