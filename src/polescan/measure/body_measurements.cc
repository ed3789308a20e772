#include "polescan/measure/body_measurements.h"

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

}  // namespace

const std::vector<std::string>& BodyMeasurementKeys() {
  static const std::vector<std::string> keys = {kStature,      kChestGirth,   kWaistGirth,
                                                kHipGirth,     kNeckGirth,    kThighGirth,
                                                kCrotchHeight, kArmLength,    kShoulderBreadth};
  return keys;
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

std::optional<double> FirstHitAbove(const TriangleMesh& mesh, double x, double y, double z_from) {
  std::optional<double> best;
  for (const auto& f : mesh.faces) {
    const Eigen::Vector3d& a = mesh.vertices[std::size_t(f[0])];
    const Eigen::Vector3d& b = mesh.vertices[std::size_t(f[1])];
    const Eigen::Vector3d& c = mesh.vertices[std::size_t(f[2])];
    // Quick reject on the x-y bounding box.
    if (x < std::min({a.x(), b.x(), c.x()}) || x > std::max({a.x(), b.x(), c.x()}) ||
        y < std::min({a.y(), b.y(), c.y()}) || y > std::max({a.y(), b.y(), c.y()})) {
      continue;
    }
    // Barycentric coordinates of (x, y) in the face's projection; points on an
    // edge count for both faces, which is harmless for the first hit.
    const double det = (b.x() - a.x()) * (c.y() - a.y()) - (c.x() - a.x()) * (b.y() - a.y());
    if (det == 0) continue;  // a vertical face: the line grazes it, its neighbours decide
    const double wb = ((x - a.x()) * (c.y() - a.y()) - (c.x() - a.x()) * (y - a.y())) / det;
    const double wc = ((b.x() - a.x()) * (y - a.y()) - (x - a.x()) * (b.y() - a.y())) / det;
    const double wa = 1.0 - wb - wc;
    if (wa < 0 || wb < 0 || wc < 0) continue;
    const double z = wa * a.z() + wb * b.z() + wc * c.z();
    if (z >= z_from && (!best || z < *best)) best = z;
  }
  return best;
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

BodyMeasurements MeasureBody(const TriangleMesh& mesh, const Landmarks& landmarks) {
  BodyMeasurements m;
  const Eigen::Vector3d lateral = LateralAxis(landmarks);
  const Eigen::Vector3d& crotch = RequireLandmark(landmarks, kLandmarkCrotch);

  m.values_mm[kStature] = MeasureStature(mesh);

  {
    const Eigen::Vector3d& left = RequireLandmark(landmarks, kLandmarkChestPointLeft);
    const Eigen::Vector3d& right = RequireLandmark(landmarks, kLandmarkChestPointRight);
    // Keep (p - axilla_left) . lateral <= 0 and (p - axilla_right) . lateral >= 0.
    const std::vector<KeepSide> under_the_arms = {{RequireLandmark(landmarks, kLandmarkAxillaLeft), lateral},
                                                  {RequireLandmark(landmarks, kLandmarkAxillaRight), -lateral}};
    m.girths[kChestGirth] = HorizontalGirth(mesh, 0.5 * (left.z() + right.z()), {left, right}, under_the_arms, kChestGirth);
  }
  {
    const Eigen::Vector3d& omphalion = RequireLandmark(landmarks, kLandmarkOmphalion);
    m.girths[kWaistGirth] = HorizontalGirth(mesh, omphalion.z(), {omphalion}, {}, kWaistGirth);
  }
  {
    const Eigen::Vector3d& buttock = RequireLandmark(landmarks, kLandmarkButtockPoint);
    m.girths[kHipGirth] = HorizontalGirth(mesh, buttock.z(), {buttock, MirrorInMidsagittalPlane(buttock, crotch, lateral)},
                                          {}, kHipGirth);
  }
  {
    const Plane plane = NeckGirthPlane(landmarks);
    const Eigen::Vector3d centre =
        0.5 * (RequireLandmark(landmarks, kLandmarkNeckFront) + RequireLandmark(landmarks, kLandmarkNeckBack));
    m.girths[kNeckGirth] = MeasureGirth(SliceMesh(mesh, plane), plane, {centre}, {}, kNeckGirth);
  }
  {
    // The right thigh lies on the -lateral side of the midsagittal plane: keep
    // (p - crotch) . lateral <= 0.
    const Eigen::Vector3d& furrow = RequireLandmark(landmarks, kLandmarkGlutealFurrowRight);
    m.girths[kThighGirth] = HorizontalGirth(mesh, furrow.z(), {furrow}, {KeepSide{crotch, lateral}}, kThighGirth);
  }
  for (const auto& [key, girth] : m.girths) m.values_mm[key] = girth.girth_mm;

  m.values_mm[kCrotchHeight] = MeasureCrotchHeight(mesh, landmarks);
  m.values_mm[kArmLength] = MeasureArmLength(landmarks);
  m.values_mm[kShoulderBreadth] = MeasureShoulderBreadth(landmarks);
  return m;
}

}  // namespace polescan
