#include "polescan/measure/body_measurements.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "polescan/util/error.h"

namespace polescan {
namespace {

// The horizontal unit vector from the right acromion to the left one.
Eigen::Vector3d LateralAxis(const Landmarks& landmarks) {
  Eigen::Vector3d lateral = RequireLandmark(landmarks, kLandmarkAcromionLeft) -
                            RequireLandmark(landmarks, kLandmarkAcromionRight);
  lateral.z() = 0;
  if (lateral.norm() < 1) {
    throw InputError("landmarks: acromion_left, acromion_right: they must lie apart horizontally (lateral axis)");
  }
  return lateral.normalized();
}

Eigen::Vector3d MirrorInMidsagittalPlane(const Eigen::Vector3d& p, const Eigen::Vector3d& crotch,
                                         const Eigen::Vector3d& lateral) {
  return p - 2.0 * (p - crotch).dot(lateral) * lateral;
}

Girth HorizontalGirth(const TriangleMesh& mesh, double z, const std::vector<Eigen::Vector3d>& references,
                      const std::vector<KeepSide>& keep, const std::string& key) {
  const Plane plane = Plane::Horizontal(z);
  return MeasureGirth(SliceMesh(mesh, plane), plane, references, keep, key);
}

// The trunk under the arms: keep (p - axilla_left) . lateral <= 0 and
// (p - axilla_right) . lateral >= 0.
std::vector<KeepSide> UnderTheArms(const Landmarks& landmarks, const Eigen::Vector3d& lateral) {
  return {{RequireLandmark(landmarks, kLandmarkAxillaLeft), lateral},
          {RequireLandmark(landmarks, kLandmarkAxillaRight), -lateral}};
}

// The unit vector from landmark `from` to landmark `to` (a limb axis).
Eigen::Vector3d LimbAxis(const Landmarks& landmarks, const char* from, const char* to) {
  const Eigen::Vector3d d = RequireLandmark(landmarks, to) - RequireLandmark(landmarks, from);
  if (d.norm() < 1) {
    throw InputError(std::string("landmarks: ") + from + ", " + to + ": they must lie apart (a limb axis)");
  }
  return d.normalized();
}

// The tape in the plane through `at` perpendicular to `axis`, around the contour of `at`.
Girth PerpendicularGirth(const TriangleMesh& mesh, const Eigen::Vector3d& at, const Eigen::Vector3d& axis,
                         const std::vector<KeepSide>& keep, const std::string& key) {
  const Plane plane(at, axis);
  return MeasureGirth(SliceMesh(mesh, plane), plane, {at}, keep, key);
}

// The largest (or smallest) girth in the planes perpendicular to to - from
// through the points from + t (to - from), t in [t_begin, t_end]: at most
// kGirthSearchStepMm apart along the axis, then at most kGirthSearchRefineMm
// apart within one step of the best of those (the first of equals). Only the
// band of faces between the end planes is sliced (the same triangles there,
// so the same contours).
Girth ExtremeGirthAlong(const TriangleMesh& mesh, const Eigen::Vector3d& from, const Eigen::Vector3d& to, double t_begin,
                        double t_end, const std::vector<KeepSide>& keep, bool largest, const std::string& key) {
  const Eigen::Vector3d axis = (to - from).normalized();
  const double length = (to - from).norm();
  const Plane begin(from + t_begin * (to - from), axis);
  const TriangleMesh band = FacesBetweenPlanes(mesh, begin, (t_end - t_begin) * length);
  std::optional<Girth> best;
  double best_t = t_begin;
  auto consider = [&](double t) {
    Girth g = PerpendicularGirth(band, from + t * (to - from), axis, keep, key);
    if (!best || (largest ? g.girth_mm > best->girth_mm : g.girth_mm < best->girth_mm)) {
      best = std::move(g);
      best_t = t;
    }
  };
  const int steps = std::max(1, int(std::ceil((t_end - t_begin) * length / kGirthSearchStepMm)));
  const double dt = (t_end - t_begin) / steps;
  for (int i = 0; i <= steps; ++i) consider(t_begin + i * dt);
  const double centre = best_t;
  const int fine = int(std::ceil(dt * length / kGirthSearchRefineMm));
  for (int i = -fine; i <= fine; ++i) {
    const double t = centre + i * (dt / fine);
    if (i != 0 && t >= t_begin && t <= t_end) consider(t);
  }
  return *best;
}

// The girth `key` of BodyMeasurementKeys(), or nullopt when `key` is not a girth.
std::optional<Girth> MeasureNamedGirth(const TriangleMesh& mesh, const Landmarks& landmarks, const std::string& key) {
  auto landmark = [&](const char* name) -> const Eigen::Vector3d& { return RequireLandmark(landmarks, name); };
  if (key == kChestGirth) {
    const Eigen::Vector3d &left = landmark(kLandmarkChestPointLeft), &right = landmark(kLandmarkChestPointRight);
    return HorizontalGirth(mesh, 0.5 * (left.z() + right.z()), {left, right},
                           UnderTheArms(landmarks, LateralAxis(landmarks)), key);
  }
  if (key == kUnderBustGirth) {
    const Eigen::Vector3d &left = landmark(kLandmarkInframammaryFoldLeft),
                          &right = landmark(kLandmarkInframammaryFoldRight);
    return HorizontalGirth(mesh, 0.5 * (left.z() + right.z()), {left, right},
                           UnderTheArms(landmarks, LateralAxis(landmarks)), key);
  }
  if (key == kWaistGirth) {
    const Eigen::Vector3d& omphalion = landmark(kLandmarkOmphalion);
    return HorizontalGirth(mesh, omphalion.z(), {omphalion}, {}, key);
  }
  if (key == kHipGirth) {
    const Eigen::Vector3d& buttock = landmark(kLandmarkButtockPoint);
    const Eigen::Vector3d mirror = MirrorInMidsagittalPlane(buttock, landmark(kLandmarkCrotch), LateralAxis(landmarks));
    return HorizontalGirth(mesh, buttock.z(), {buttock, mirror}, {}, key);
  }
  if (key == kNeckGirth) {
    const Plane plane = NeckGirthPlane(landmarks);
    const Eigen::Vector3d centre = 0.5 * (landmark(kLandmarkNeckFront) + landmark(kLandmarkNeckBack));
    return MeasureGirth(SliceMesh(mesh, plane), plane, {centre}, {}, key);
  }
  // The right leg lies on the -lateral side of the midsagittal plane: keep
  // (p - crotch) . lateral <= 0. The right arm lies beyond the right armpit:
  // keep (p - axilla_right) . lateral <= 0.
  const auto right_leg = [&] { return std::vector<KeepSide>{{landmark(kLandmarkCrotch), LateralAxis(landmarks)}}; };
  const auto right_arm = [&] {
    return std::vector<KeepSide>{{landmark(kLandmarkAxillaRight), LateralAxis(landmarks)}};
  };
  if (key == kThighGirth) {
    const Eigen::Vector3d& furrow = landmark(kLandmarkGlutealFurrowRight);
    return HorizontalGirth(mesh, furrow.z(), {furrow}, right_leg(), key);
  }
  if (key == kKneeGirth) {
    return PerpendicularGirth(mesh, landmark(kLandmarkKneeRight),
                              LimbAxis(landmarks, kLandmarkLateralFemoralEpicondyleRight, kLandmarkLateralMalleolusRight),
                              right_leg(), key);
  }
  if (key == kCalfGirth || key == kAnkleGirth) {
    LimbAxis(landmarks, kLandmarkLateralFemoralEpicondyleRight, kLandmarkLateralMalleolusRight);  // they lie apart
    const Eigen::Vector3d &knee = landmark(kLandmarkLateralFemoralEpicondyleRight),
                          &ankle = landmark(kLandmarkLateralMalleolusRight);
    return key == kCalfGirth ? ExtremeGirthAlong(mesh, knee, ankle, 0.20, 0.50, right_leg(), true, key)
                             : ExtremeGirthAlong(mesh, ankle, knee, 0.0, 0.35, right_leg(), false, key);
  }
  if (key == kUpperArmGirth) {
    const Eigen::Vector3d middle = 0.5 * (landmark(kLandmarkAcromionRight) + landmark(kLandmarkRadialeRight));
    return PerpendicularGirth(mesh, middle, LimbAxis(landmarks, kLandmarkAcromionRight, kLandmarkRadialeRight),
                              right_arm(), key);
  }
  if (key == kWristGirth) {
    return PerpendicularGirth(mesh, landmark(kLandmarkStylionRight),
                              LimbAxis(landmarks, kLandmarkRadialeRight, kLandmarkStylionRight), right_arm(), key);
  }
  return std::nullopt;
}

// The length `key` of BodyMeasurementKeys() (a height, breadth or length),
// or nullopt when `key` is not one.
std::optional<double> MeasureNamedLength(const TriangleMesh& mesh, const Landmarks& landmarks, const std::string& key) {
  if (key == kStature) return MeasureStature(mesh);
  if (key == kCrotchHeight) return MeasureCrotchHeight(mesh, landmarks);
  if (key == kArmLength) return MeasureArmLength(landmarks);
  if (key == kShoulderBreadth) return MeasureShoulderBreadth(landmarks);
  if (key == kCervicaleHeight) return MeasureHeightAboveFloor(landmarks, kLandmarkCervicale);
  if (key == kWaistHeight) return MeasureHeightAboveFloor(landmarks, kLandmarkOmphalion);
  return std::nullopt;
}

}  // namespace

const std::vector<std::string>& BodyMeasurementKeys() {
  static const std::vector<std::string> keys = {
      kStature,        kChestGirth,  kWaistGirth,    kHipGirth,      kNeckGirth,     kThighGirth,
      kCrotchHeight,   kArmLength,   kShoulderBreadth, kCervicaleHeight, kWaistHeight, kUnderBustGirth,
      kKneeGirth,      kCalfGirth,   kAnkleGirth,    kUpperArmGirth, kWristGirth};
  return keys;
}

const std::vector<std::string>& BodyMeasurementKeys(Sex sex) {
  static const std::vector<std::string> men = [] {
    std::vector<std::string> keys;
    for (const std::string& key : BodyMeasurementKeys()) {
      if (key != kUnderBustGirth) keys.push_back(key);
    }
    return keys;
  }();
  return sex == Sex::kFemale ? BodyMeasurementKeys() : men;
}

const Eigen::Vector3d& RequireLandmark(const Landmarks& landmarks, const std::string& name) {
  auto it = landmarks.find(name);
  if (it == landmarks.end()) throw InputError::At("", "landmarks: " + name, "missing");
  if (!it->second.allFinite()) throw InputError::At("", "landmarks: " + name, "not a finite point");
  return it->second;
}

double MeasureStature(const TriangleMesh& mesh) {
  if (mesh.vertices.empty()) throw InputError("stature: the mesh has no vertices");
  double top = -std::numeric_limits<double>::infinity();
  for (const auto& v : mesh.vertices) top = std::max(top, v.z());
  return top;
}

std::vector<double> VerticalLineHits(const TriangleMesh& mesh, double x, double y) {
  std::vector<double> hits;
  for (const auto& f : mesh.faces) {
    const Eigen::Vector3d& a = mesh.vertices[std::size_t(f[0])];
    const Eigen::Vector3d& b = mesh.vertices[std::size_t(f[1])];
    const Eigen::Vector3d& c = mesh.vertices[std::size_t(f[2])];
    // Quick reject on the x-y bounding box.
    if (x < std::min({a.x(), b.x(), c.x()}) || x > std::max({a.x(), b.x(), c.x()}) ||
        y < std::min({a.y(), b.y(), c.y()}) || y > std::max({a.y(), b.y(), c.y()})) {
      continue;
    }
    // Barycentric coordinates of (x, y) in the face's projection; a point on an
    // edge counts for both faces, which is harmless for the first or last hit.
    const double det = (b.x() - a.x()) * (c.y() - a.y()) - (c.x() - a.x()) * (b.y() - a.y());
    if (det == 0) continue;  // a vertical face: the line grazes it, its neighbours decide
    const double wb = ((x - a.x()) * (c.y() - a.y()) - (c.x() - a.x()) * (y - a.y())) / det;
    const double wc = ((b.x() - a.x()) * (y - a.y()) - (x - a.x()) * (b.y() - a.y())) / det;
    const double wa = 1.0 - wb - wc;
    if (wa < 0 || wb < 0 || wc < 0) continue;
    hits.push_back(wa * a.z() + wb * b.z() + wc * c.z());
  }
  std::sort(hits.begin(), hits.end());
  return hits;
}

std::optional<double> FirstHitAbove(const TriangleMesh& mesh, double x, double y, double z_from) {
  for (const double z : VerticalLineHits(mesh, x, y)) {
    if (z >= z_from) return z;
  }
  return std::nullopt;
}

double MeasureCrotchHeight(const TriangleMesh& mesh, const Landmarks& landmarks) {
  const Eigen::Vector3d& crotch = RequireLandmark(landmarks, kLandmarkCrotch);
  if (mesh.vertices.empty()) throw InputError("crotch_height: the mesh has no vertices");
  const double below = mesh.Min().z() - 1.0;
  const std::optional<double> hit = FirstHitAbove(mesh, crotch.x(), crotch.y(), below);
  if (!hit) throw InputError("crotch_height: no surface above the crotch landmark");
  return *hit;
}

double MeasureArmLength(const Landmarks& landmarks) {
  const Eigen::Vector3d& acromion = RequireLandmark(landmarks, kLandmarkAcromionRight);
  const Eigen::Vector3d& radiale = RequireLandmark(landmarks, kLandmarkRadialeRight);
  const Eigen::Vector3d& stylion = RequireLandmark(landmarks, kLandmarkStylionRight);
  return (acromion - radiale).norm() + (radiale - stylion).norm();
}

double MeasureShoulderBreadth(const Landmarks& landmarks) {
  return (RequireLandmark(landmarks, kLandmarkAcromionLeft) - RequireLandmark(landmarks, kLandmarkAcromionRight)).norm();
}

double MeasureHeightAboveFloor(const Landmarks& landmarks, const std::string& name) {
  return RequireLandmark(landmarks, name).z();
}

Plane NeckGirthPlane(const Landmarks& landmarks) {
  const Eigen::Vector3d& front = RequireLandmark(landmarks, kLandmarkNeckFront);
  const Eigen::Vector3d& back = RequireLandmark(landmarks, kLandmarkNeckBack);
  const Eigen::Vector3d lateral = LateralAxis(landmarks);
  // The plane holds the front-to-back line and the lateral axis; its normal
  // lateral x (back - front) points up for a body facing +X.
  Eigen::Vector3d normal = lateral.cross(back - front);
  if (normal.norm() < 1e-6 * (back - front).norm() || (back - front).norm() < 1) {
    throw InputError("landmarks: neck_front, neck_back: they must lie apart, front to back");
  }
  if (normal.z() < 0) normal = -normal;
  return Plane(front, normal);
}

BodyMeasurements MeasureBody(const TriangleMesh& mesh, const Landmarks& landmarks,
                             const std::vector<std::string>& keys) {
  BodyMeasurements m;
  for (const std::string& key : keys) {
    if (m.values_mm.count(key)) throw InputError("measurements: " + key + ": asked for twice");
    if (std::optional<Girth> girth = MeasureNamedGirth(mesh, landmarks, key)) {
      m.values_mm[key] = girth->girth_mm;
      m.girths[key] = std::move(*girth);
    } else if (const std::optional<double> length = MeasureNamedLength(mesh, landmarks, key)) {
      m.values_mm[key] = *length;
    } else {
      throw InputError("measurements: " + key + ": not a body measurement (BodyMeasurementKeys())");
    }
  }
  return m;
}

}  // namespace polescan
