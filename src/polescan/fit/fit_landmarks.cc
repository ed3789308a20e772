#include "polescan/fit/fit_landmarks.h"

#include <algorithm>
#include <cmath>

#include <Eigen/Dense>

#include "polescan/body/body_parts.h"
#include "polescan/geometry/principal_axis.h"
#include "polescan/measure/landmarks.h"
#include "polescan/measure/slice.h"
#include "polescan/mesh/closest_point.h"

namespace polescan {
namespace {

// The points' principal axis, through their mean, pointing down.
AxisLine DownwardAxis(const std::vector<Eigen::Vector3d>& points) {
  const PrincipalAxis<3> principal = FindPrincipalAxis(points);
  AxisLine axis;
  axis.point = principal.mean;
  axis.direction = principal.direction.z() > 0 ? Eigen::Vector3d(-principal.direction) : principal.direction;
  return axis;
}

// Centroids of thin slabs across the points of one region, along its
// principal axis, between fractions lo and hi of its length (from the end
// nearer the shoulder: the higher one).
void AddSlabCentroids(const std::vector<Eigen::Vector3d>& points, double lo, double hi, int slabs,
                      std::vector<Eigen::Vector3d>* centroids) {
  const AxisLine axis = DownwardAxis(points);
  std::vector<double> t;
  for (const Eigen::Vector3d& p : points) t.push_back((p - axis.point).dot(axis.direction));
  std::vector<double> sorted = t;
  std::sort(sorted.begin(), sorted.end());
  const double t0 = sorted[sorted.size() / 100], t1 = sorted[sorted.size() - 1 - sorted.size() / 100];
  const double half = 0.015 * (t1 - t0);
  for (int k = 0; k < slabs; ++k) {
    const double at = t0 + (lo + (hi - lo) * k / (slabs - 1)) * (t1 - t0);
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    int count = 0;
    for (std::size_t i = 0; i < points.size(); ++i) {
      if (std::abs(t[i] - at) <= half) sum += points[i], ++count;
    }
    if (count > 0) centroids->push_back(sum / count);
  }
}

// Where the segments of closed contours cross the level signed_distance = 0
// of `f` (linear along each segment).
template <class F>
std::vector<Eigen::Vector3d> Crossings(const std::vector<Contour>& contours, F f) {
  std::vector<Eigen::Vector3d> out;
  for (const Contour& c : contours) {
    for (std::size_t i = 0; i < c.points.size(); ++i) {
      const Eigen::Vector3d& a = c.points[i];
      const Eigen::Vector3d& b = c.points[(i + 1) % c.points.size()];
      const double fa = f(a), fb = f(b);
      if ((fa < 0) != (fb < 0)) out.push_back(a + fa / (fa - fb) * (b - a));
    }
  }
  return out;
}

// How far the acromion found from the arm may lie from the template's guess
// (the guesses lay up to 37 mm from the true acromia on 20 study subjects).
constexpr double kMaxAcromionMoveMm = 60;

}  // namespace

std::optional<NeckTape> FindNeckTape(const TriangleMesh& mesh, const Eigen::Vector3d& cervicale,
                                     const Eigen::Vector3d& submental, double neck_depth_mm) {
  constexpr double kBackAboveCervicaleMm = 14.5, kMinTiltDeg = 12, kMaxTiltDeg = 30;
  const std::vector<Contour> midline = SliceMesh(mesh, Plane(cervicale, Eigen::Vector3d::UnitY()));
  // The back: the most posterior point of the midline at its height, near the cervicale.
  const double z_back = cervicale.z() + kBackAboveCervicaleMm;
  std::optional<Eigen::Vector3d> back;
  for (const Eigen::Vector3d& p : Crossings(midline, [&](const Eigen::Vector3d& q) { return q.z() - z_back; })) {
    if (std::abs(p.x() - cervicale.x()) < 60 && (!back || p.x() < back->x())) back = p;
  }
  if (!back) return std::nullopt;
  // The lean: the plane passes under the chin in front and above the cervicale behind.
  const double rise = (cervicale.z() + 15) - (submental.z() - 15) + 12;
  const double tilt = std::clamp(std::atan2(rise, neck_depth_mm), kMinTiltDeg * M_PI / 180, kMaxTiltDeg * M_PI / 180);
  const Eigen::Vector3d axis(std::sin(tilt), 0, std::cos(tilt));
  const Eigen::Vector3d forwards(std::cos(tilt), 0, -std::sin(tilt));
  // The front: the nearest crossing of the tape plane with the midline, at least 40 mm in front of the back.
  std::optional<Eigen::Vector3d> front;
  for (const Eigen::Vector3d& p : Crossings(midline, [&](const Eigen::Vector3d& q) { return axis.dot(q - *back); })) {
    const double ahead = forwards.dot(p - *back);
    if (ahead > 40 && ahead < 250 && (!front || ahead < forwards.dot(*front - *back))) front = p;
  }
  if (!front) return std::nullopt;
  return NeckTape{*front, *back, tilt * 180 / M_PI};
}

std::optional<AxisLine> ArmAxis(const TriangleMesh& mesh, int upper_arm_label, int forearm_label) {
  std::vector<Eigen::Vector3d> upper, fore;
  for (int v = 0; v < mesh.num_vertices(); ++v) {
    const int label = mesh.vertex_labels[std::size_t(v)];
    if (label == upper_arm_label) upper.push_back(mesh.vertices[std::size_t(v)]);
    if (label == forearm_label) fore.push_back(mesh.vertices[std::size_t(v)]);
  }
  if (upper.size() < 50 || fore.size() < 50) return std::nullopt;
  std::vector<Eigen::Vector3d> centroids;
  AddSlabCentroids(upper, 0.35, 0.85, 8, &centroids);
  AddSlabCentroids(fore, 0.10, 0.80, 8, &centroids);
  if (centroids.size() < 4) return std::nullopt;
  return DownwardAxis(centroids);
}

std::optional<Eigen::Vector3d> AcromionFromArm(const TriangleMesh& mesh, const AxisLine& axis, int side,
                                               const Eigen::Vector3d& start) {
  constexpr double kJointBelowMm = 40, kBeyondJointMm = 14;
  const Eigen::Vector3d& d = axis.direction;
  if (d.z() > -0.1) return std::nullopt;  // an arm raised to the horizontal: no shoulder top above the joint
  const Eigen::Vector3d outwards = Eigen::Vector3d(0, side, 0);
  double z = start.z();
  std::optional<Eigen::Vector3d> found;
  for (int round = 0; round < 4; ++round) {
    // The joint's point of the axis, kJointBelowMm under the acromion's height.
    const Eigen::Vector3d joint = axis.point + (z - kJointBelowMm - axis.point.z()) / d.z() * d;
    const Eigen::Vector3d at = joint + kBeyondJointMm * outwards;
    const std::vector<double> hits = VerticalLineHits(mesh, at.x(), at.y());
    if (hits.empty()) return found;
    found = Eigen::Vector3d(at.x(), at.y(), hits.back());
    z = hits.back();
  }
  return found;
}

Landmarks FitLandmarks(const BodyTemplate& body_template, const std::vector<Eigen::Vector3d>& shaped,
                       const TriangleMesh& fitted, const Eigen::Matrix3d& turn, const Eigen::Vector3d& centre) {
  Landmarks out;
  const ClosestPointGrid grid(fitted, 15.0);
  for (const auto& [name, v] : body_template.landmark_vertices) {
    MeshPoint m;
    out[name] = grid.Closest(shaped[std::size_t(v)], 100.0, &m) ? m.point : fitted.vertices[std::size_t(v)];
  }
  const auto top = std::max_element(fitted.vertices.begin(), fitted.vertices.end(),
                                    [](const Eigen::Vector3d& a, const Eigen::Vector3d& b) { return a.z() < b.z(); });
  out["vertex"] = *top;
  // The fit in the subject's own frame (labels kept: the arms are found by them).
  const auto to_own = [&](const Eigen::Vector3d& p) -> Eigen::Vector3d { return turn.transpose() * (p - centre); };
  TriangleMesh own = fitted;
  for (Eigen::Vector3d& p : own.vertices) p = to_own(p);
  const SurfaceLandmarks found = FindSurfaceLandmarks(own);
  auto put = [&](const char* name, const std::optional<Eigen::Vector3d>& p) {
    if (p) out[name] = turn * *p + centre;
  };
  for (int side : {+1, -1}) {
    const std::optional<AxisLine> axis = ArmAxis(own, side > 0 ? kPartUpperArmLeft : kPartUpperArmRight,
                                                 side > 0 ? kPartForearmLeft : kPartForearmRight);
    const char* name = side > 0 ? kLandmarkAcromionLeft : kLandmarkAcromionRight;
    if (!axis) continue;
    // Kept only near the template's guess: an arm whose axis misses the
    // shoulder (a pose the shape fit did not follow) would send the search
    // down onto the hip or the hand.
    const Eigen::Vector3d guess = to_own(out.at(name));
    const std::optional<Eigen::Vector3d> acromion = AcromionFromArm(own, *axis, side, guess);
    if (acromion && (*acromion - guess).norm() <= kMaxAcromionMoveMm) put(name, acromion);
  }
  put(kLandmarkCrotch, found.crotch);
  if (found.submental) {
    const Eigen::Vector3d cervicale = to_own(out.at(kLandmarkCervicale));
    const double depth = (out.at(kLandmarkNeckFront) - out.at(kLandmarkNeckBack)).norm();
    if (const std::optional<NeckTape> tape = FindNeckTape(own, cervicale, *found.submental, depth)) {
      put(kLandmarkNeckFront, tape->front);
      put(kLandmarkNeckBack, tape->back);
    }
  }
  put(kLandmarkAxillaLeft, found.axilla_left);
  put(kLandmarkAxillaRight, found.axilla_right);
  put("submental", found.submental);
  // The buttock point: the most posterior point of the right buttock, between
  // the crotch and a tenth of the stature above it.
  if (found.crotch) {
    const double z0 = found.crotch->z() + 10, z1 = found.crotch->z() + 0.1 * found.stature_mm;
    std::optional<Eigen::Vector3d> back;
    for (const Eigen::Vector3d& p : own.vertices) {
      if (p.z() < z0 || p.z() > z1 || p.y() > -15 || p.y() < -150) continue;
      if (!back || p.x() < back->x()) back = p;
    }
    put(kLandmarkButtockPoint, back);
  }
  // The bust points: the most anterior point of the chest on either side,
  // between 20 and 250 mm below the armpits (a woman's chest points; on a man
  // the belly or the chest's lower edge may lie further forward).
  if (found.axilla_left && found.axilla_right) {
    const double top = std::min(found.axilla_left->z(), found.axilla_right->z()) - 20, bottom = top - 230;
    for (int side : {+1, -1}) {
      std::optional<Eigen::Vector3d> front;
      for (const Eigen::Vector3d& p : own.vertices) {
        if (p.z() < bottom || p.z() > top || side * p.y() < 40 || side * p.y() > 150) continue;
        if (!front || p.x() > front->x()) front = p;
      }
      put(side > 0 ? "bust_point_left" : "bust_point_right", front);
    }
  }
  return out;
}

}  // namespace polescan
