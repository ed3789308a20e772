#include "polescan/simulate/placement.h"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>

#include "polescan/measure/landmarks.h"
#include "polescan/rig/rig.h"
#include "polescan/util/error.h"

namespace polescan {
namespace {

bool AxisVector(const std::string& text, Eigen::Vector3d* axis) {
  if (text.size() != 2 || (text[0] != '+' && text[0] != '-')) return false;
  const double sign = text[0] == '+' ? 1.0 : -1.0;
  switch (text[1]) {
    case 'x': *axis = sign * Eigen::Vector3d::UnitX(); return true;
    case 'y': *axis = sign * Eigen::Vector3d::UnitY(); return true;
    case 'z': *axis = sign * Eigen::Vector3d::UnitZ(); return true;
    default: return false;
  }
}

bool UnitScale(const std::string& units, double* scale) {
  if (units == "mm") *scale = 1;
  else if (units == "cm") *scale = 10;
  else if (units == "dm") *scale = 100;
  else if (units == "m") *scale = 1000;
  else return false;
  return true;
}

std::string AxisName(const Eigen::Vector3d& axis) {
  const char* names[] = {"x", "y", "z"};
  int i = 0;
  axis.cwiseAbs().maxCoeff(&i);
  return std::string(axis[i] > 0 ? "+" : "-") + names[i];
}

}  // namespace

bool MeshPlacementOptions::Check(std::string* why) const {
  double scale;
  Eigen::Vector3d u, f;
  if (!UnitScale(units, &scale)) {
    if (why) *why = "--mesh-units: unknown unit \"" + units + "\" (mm, cm, dm or m)";
    return false;
  }
  if (!AxisVector(up, &u)) {
    if (why) *why = "--mesh-up: \"" + up + "\" is not one of +x -x +y -y +z -z";
    return false;
  }
  if (!AxisVector(front, &f)) {
    if (why) *why = "--mesh-front: \"" + front + "\" is not one of +x -x +y -y +z -z";
    return false;
  }
  if (std::abs(u.dot(f)) > 0.5) {
    if (why) *why = "--mesh-up and --mesh-front must be different axes";
    return false;
  }
  return true;
}

Eigen::Vector3d FacingFromFeet(const TriangleMesh& standing) {
  const double height = standing.Max().z() - standing.Min().z();
  const double floor = standing.Min().z();
  // Area-weighted centroids of the faces in two slabs: the feet (up to 4% of
  // the height: soles, toes, heels) and the ankles above them (6-10%).
  Eigen::Vector2d feet = Eigen::Vector2d::Zero(), ankles = Eigen::Vector2d::Zero();
  double feet_area = 0, ankle_area = 0;
  for (int f = 0; f < standing.num_faces(); ++f) {
    const auto& face = standing.faces[std::size_t(f)];
    const Eigen::Vector3d c = (standing.vertices[std::size_t(face[0])] + standing.vertices[std::size_t(face[1])] +
                               standing.vertices[std::size_t(face[2])]) / 3;
    const double h = (c.z() - floor) / height, a = standing.FaceArea(f);
    if (h < 0.04) {
      feet += a * c.head<2>();
      feet_area += a;
    } else if (h > 0.06 && h < 0.10) {
      ankles += a * c.head<2>();
      ankle_area += a;
    }
  }
  if (feet_area <= 0 || ankle_area <= 0) return Eigen::Vector3d::Zero();
  const Eigen::Vector2d d = feet / feet_area - ankles / ankle_area;
  if (d.norm() < 10) return Eigen::Vector3d::Zero();
  const Eigen::Vector2d u = d.normalized();
  const double cos30 = std::cos(30 * M_PI / 180);
  if (std::abs(u.x()) >= cos30) return Eigen::Vector3d(u.x() > 0 ? 1 : -1, 0, 0);
  if (std::abs(u.y()) >= cos30) return Eigen::Vector3d(0, u.y() > 0 ? 1 : -1, 0);
  return Eigen::Vector3d::Zero();
}

TriangleMesh PlaceStanding(TriangleMesh mesh, const MeshPlacementOptions& options, const std::string& source,
                           std::vector<std::string>* warnings) {
  std::string why;
  if (!options.Check(&why)) throw InputError(why);
  double scale = 1;
  UnitScale(options.units, &scale);
  Eigen::Vector3d up, front;
  AxisVector(options.up, &up);
  AxisVector(options.front, &front);
  // Rows of the rotation are the file's axes that become world X, Y, Z.
  Eigen::Matrix3d world_from_file;
  world_from_file.row(0) = front.transpose();
  world_from_file.row(2) = up.transpose();
  world_from_file.row(1) = up.cross(front).transpose();
  if (mesh.vertices.empty()) throw InputError::At(source, "vertex", "the mesh has no vertices");
  // The size first, before anything grows with it (a rig planner sampling a
  // 1.7 km person runs out of memory).
  const double file_height = (mesh.Max() - mesh.Min()).dot(up.cwiseAbs());
  const double height = file_height * scale;
  if (!(height >= kMinStatureMm && height <= kMaxStatureMm)) {
    // A lying or sideways mesh first (the axis along which it is a person's
    // height in the given units), then other units along the given axis.
    std::string hint;
    const Eigen::Vector3d extent = (mesh.Max() - mesh.Min()) * scale;
    int longest = 0;
    extent.maxCoeff(&longest);
    if (extent[longest] >= kMinStatureMm && extent[longest] <= kMaxStatureMm && extent[longest] > 1.1 * height) {
      hint = fmt::format("; the file is {:.0f} mm along its {} axis: --mesh-up +{} or -{}?", extent[longest],
                         "xyz"[longest], "xyz"[longest], "xyz"[longest]);
    }
    for (const char* u : {"mm", "cm", "dm", "m"}) {
      double s = 1;
      UnitScale(u, &s);
      if (hint.empty() && file_height * s >= kMinStatureMm && file_height * s <= kMaxStatureMm) {
        hint = fmt::format("; with --mesh-units {} it would be {:.0f} mm", u, file_height * s);
      }
    }
    throw InputError::At(source, hint.find("--mesh-up") != std::string::npos ? "--mesh-up" : "--mesh-units",
                         fmt::format("the subject is {:.0f} mm tall along {} in {} (a person is {:.1f}-{:.1f} m){}",
                                     height, options.up, options.units, kMinStatureMm / 1000, kMaxStatureMm / 1000,
                                     hint.empty() ? "; check --mesh-units and --mesh-up" : hint));
  }
  mesh.Scale(scale);
  mesh.Transform(Rigid3d(world_from_file, Eigen::Vector3d::Zero()));
  const Eigen::Vector3d lo = mesh.Min(), hi = mesh.Max();
  mesh.Transform(Rigid3d(Eigen::Matrix3d::Identity(), Eigen::Vector3d(-0.5 * (lo.x() + hi.x()), -0.5 * (lo.y() + hi.y()), -lo.z())));
  if (warnings) {
    const double width = std::max(hi.x() - lo.x(), hi.y() - lo.y());
    if (width > 1.1 * height) {
      warnings->push_back(fmt::format("{}: {:.0f} mm wide but {:.0f} mm tall along --mesh-up {}: is that the up axis?",
                                      source, width, height, options.up));
    }
    // The facing the body shows, in the file's axes.
    const Eigen::Vector3d facing = FacingFromFeet(mesh);
    if (facing.squaredNorm() > 0 && facing.x() < 0.5) {
      const std::string file_axis = AxisName(world_from_file.transpose() * facing);
      warnings->push_back(fmt::format("{}: the feet point along {} of the file, but --mesh-front is {}: the subject "
                                      "would face {} in the rig instead of +X (give --mesh-front {})",
                                      source, file_axis, options.front, AxisName(facing), file_axis));
    }
  }
  return mesh;
}

TriangleMesh PlaceMeshSubject(TriangleMesh mesh, const MeshPlacementOptions& options, const std::string& source,
                              std::vector<std::string>* warnings) {
  mesh = PlaceStanding(std::move(mesh), options, source, warnings);
  const SurfaceLandmarks landmarks = FindSurfaceLandmarks(mesh);
  mesh.vertex_zones = ZonesAroundLandmarks(mesh, landmarks);
  if (mesh.vertex_zones.empty() && warnings) {
    std::string why;
    for (const std::string& w : landmarks.not_found) why += (why.empty() ? "" : "; ") + w;
    warnings->push_back(fmt::format("{}: chin, armpit and groin zones unknown ({})", source, why));
  }
  return mesh;
}

FieldOfView CheckFieldOfView(const Rig& rig, const std::vector<Rigid3d>& world_from_camera, const TriangleMesh& subject) {
  if (world_from_camera.size() != rig.rangefinders.size()) throw InternalError("CheckFieldOfView: one pose per rangefinder");
  const std::size_t n = rig.rangefinders.size();
  std::vector<Rigid3d> camera_from_world, projector_from_world;
  for (std::size_t r = 0; r < n; ++r) {
    camera_from_world.push_back(world_from_camera[r].Inverse());
    projector_from_world.push_back((world_from_camera[r] * rig.rangefinders[r].camera_from_projector).Inverse());
  }
  // Per face (its centroid): the rangefinders whose camera and projector both have it in view.
  std::vector<double> top_seen(n, -1e300);
  std::vector<char> seen(subject.faces.size(), 0);
  std::vector<double> height(subject.faces.size(), 0);  // of each face's centroid
  double total_area = 0;
  for (std::size_t f = 0; f < subject.faces.size(); ++f) {
    const auto& face = subject.faces[f];
    const Eigen::Vector3d c = (subject.vertices[std::size_t(face[0])] + subject.vertices[std::size_t(face[1])] +
                               subject.vertices[std::size_t(face[2])]) / 3;
    height[f] = c.z();
    total_area += subject.FaceArea(int(f));
    for (std::size_t r = 0; r < n; ++r) {
      const Rangefinder& rf = rig.rangefinders[r];
      const Eigen::Vector3d qc = camera_from_world[r] * c, qp = projector_from_world[r] * c;
      if (qc.z() <= 0 || qp.z() <= 0) continue;
      if (!rf.camera.Contains(rf.camera.Project(qc)) || !rf.projector.lens.Contains(rf.projector.lens.Project(qp))) continue;
      seen[f] = 1;
      top_seen[r] = std::max(top_seen[r], c.z());
    }
  }
  FieldOfView view;
  view.subject_top_mm = subject.Max().z();
  const double highest = *std::max_element(top_seen.begin(), top_seen.end());
  if (highest < -1e299) return view;
  view.in_view = true;
  view.highest_seen_mm = highest;
  for (std::size_t r = 0; r < n; ++r) {
    if (top_seen[r] >= highest - 50) view.highest_views.push_back(rig.rangefinders[r].id);
  }
  double unseen_below = 0;
  for (std::size_t f = 0; f < subject.faces.size(); ++f) {
    if (!seen[f] && height[f] < highest - 10) unseen_below += subject.FaceArea(int(f));
  }
  if (total_area > 0) view.unseen_below_fraction = unseen_below / total_area;
  return view;
}

std::vector<std::string> FieldOfViewWarnings(const FieldOfView& view, const std::string& rig_id,
                                             const std::string& source) {
  std::vector<std::string> out;
  if (!view.in_view) {
    out.push_back(fmt::format("{}: no rangefinder of rig {} has the subject in view", source, rig_id));
    return out;
  }
  if (view.missing_top_mm() > 10) {
    std::string names;
    for (const std::string& id : view.highest_views) names += (names.empty() ? "" : ", ") + id;
    out.push_back(fmt::format("{}: the subject is {:.0f} mm tall, and no rangefinder sees above {:.0f} mm (the highest "
                              "views: {}): the top {:.0f} mm will be missing",
                              source, view.subject_top_mm, view.highest_seen_mm, names, view.missing_top_mm()));
  }
  if (view.unseen_below_fraction > 0.005) {
    out.push_back(fmt::format("{}: {:.1f}% of the surface below {:.0f} mm lies outside every rangefinder's view (wider "
                              "than the rig's views)",
                              source, 100 * view.unseen_below_fraction, view.highest_seen_mm));
  }
  return out;
}

nlohmann::json FieldOfViewJson(const FieldOfView& view) {
  if (!view.in_view) {
    return {{"in_view", false}, {"subject_top_mm", view.subject_top_mm}, {"highest_seen_mm", nullptr},
            {"highest_views", nlohmann::json::array()}, {"missing_top_mm", nullptr}, {"unseen_below_fraction", nullptr}};
  }
  return {{"in_view", true},
          {"subject_top_mm", view.subject_top_mm},
          {"highest_seen_mm", view.highest_seen_mm},
          {"highest_views", view.highest_views},
          {"missing_top_mm", std::max(0.0, view.missing_top_mm())},
          {"unseen_below_fraction", view.unseen_below_fraction}};
}

}  // namespace polescan
