// Placing a user's mesh as a standing subject: unit conversion, axis
// conventions, and standing it on the floor at the rig centre.
#pragma once

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "polescan/geometry/rigid3.h"
#include "polescan/mesh/triangle_mesh.h"

namespace polescan {

struct Rig;

struct MeshPlacementOptions {
  std::string units = "mm";  // mm, cm, dm or m: the unit of the file's coordinates
  std::string up = "+z";     // the file's axis pointing up: +x -x +y -y +z -z
  std::string front = "+x";  // the file's axis the subject faces (the rigs' subjects face +X)
  bool Check(std::string* why) const;
};

// A person's stature, mm: a placed mesh outside this range is refused.
constexpr double kMinStatureMm = 500, kMaxStatureMm = 2500;

// Scales to mm, turns `up` to +Z and `front` to +X, then moves the mesh so its
// lowest point is on the floor (z = 0) and the centre of its bounding box is
// above the rig centre (x = y = 0). `source` names the file in errors and
// warnings: a height outside kMinStatureMm..kMaxStatureMm is an InputError
// naming the units assumed (and the units that would give a person). Into
// `warnings` (when given): a mesh wider than tall (the up axis may be wrong)
// and a facing that disagrees with the body's own (the feet point forward:
// FacingFromFeet).
TriangleMesh PlaceStanding(TriangleMesh mesh, const MeshPlacementOptions& options, const std::string& source = "mesh",
                           std::vector<std::string>* warnings = nullptr);

// A user's mesh as a subject: PlaceStanding, then the chin, armpit and groin
// zones found on the body itself (measure/landmarks.h) into vertex_zones.
// Where a landmark is not found the zones stay empty (unknown, not none) and
// a warning says why.
TriangleMesh PlaceMeshSubject(TriangleMesh mesh, const MeshPlacementOptions& options, const std::string& source,
                              std::vector<std::string>* warnings);

// The horizontal direction a standing body (+Z up, feet on z = 0) faces,
// from its feet: the toes reach farther forward of the ankles than the heels
// reach behind them, so the feet's centroid lies ahead of the ankles'. A unit
// vector along +-X or +-Y, or zero when the feet do not tell (the offset is
// under 10 mm or not within 30 degrees of an axis).
Eigen::Vector3d FacingFromFeet(const TriangleMesh& standing);

// How a subject fits the rig's views (camera and projector both, occlusion
// ignored), judged per face centroid.
struct FieldOfView {
  bool in_view = false;            // some rangefinder has part of the subject in view
  double subject_top_mm = 0;       // the subject's highest point (world z)
  double highest_seen_mm = 0;      // the highest face centroid any rangefinder sees (in_view only)
  std::vector<std::string> highest_views;  // the rangefinders seeing within 50 mm of that height
  double unseen_below_fraction = 0;        // of the surface area, below highest_seen - 10 mm, outside every view
  double missing_top_mm() const { return subject_top_mm - highest_seen_mm; }
};
FieldOfView CheckFieldOfView(const Rig& rig, const std::vector<Rigid3d>& world_from_camera, const TriangleMesh& subject);

// Warnings for a subject that does not fit the rig's views: the height above
// the highest point any rangefinder sees (more than 10 mm), naming the
// rangefinders that see highest, and the share of the surface below it
// outside every view (more than 0.5%).
std::vector<std::string> FieldOfViewWarnings(const FieldOfView& view, const std::string& rig_id,
                                             const std::string& source);
nlohmann::json FieldOfViewJson(const FieldOfView& view);

}  // namespace polescan
