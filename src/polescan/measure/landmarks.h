// Landmarks found on the surface of any standing human body mesh (a scan, a
// fitted template, a user's mesh, the generator's body), from plane slices
// alone: no template, no parameters. The mesh stands on the floor with +Z up
// and faces +X (the rigs' convention; simulate/placement.h puts a user's mesh
// so), in an A-pose: arms apart from the trunk below the armpits, legs apart
// below the crotch.
//
//   const SurfaceLandmarks l = FindSurfaceLandmarks(mesh);
//   if (l.crotch) ... ;                       // the top of the gap between the legs
//   mesh.vertex_zones = ZonesAroundLandmarks(mesh, l);  // chin, armpit and groin zones
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "polescan/mesh/triangle_mesh.h"

namespace polescan {

struct SurfaceLandmarks {
  double stature_mm = 0;                        // top of the mesh above its lowest point
  std::optional<Eigen::Vector3d> crotch;        // lowest point of the trunk's midline (sagittal) section
  std::optional<Eigen::Vector3d> axilla_left;   // +Y side (the subject faces +X): the top of the arm-trunk gap
  std::optional<Eigen::Vector3d> axilla_right;  // -Y side
  std::optional<Eigen::Vector3d> submental;     // under the chin, on the front profile between throat and chin
  std::vector<std::string> not_found;           // why each missing landmark is missing
};

SurfaceLandmarks FindSurfaceLandmarks(const TriangleMesh& standing);

// The zones a multi-view scanner sees badly, as spheres around the landmarks
// (the body generator marks its own zones with the same radii): vertices
// within kSubmentalRadiusMm of the submental point (kZoneSubmental of
// body/body_parts.h), kAxillaryRadiusMm of either axilla, kGroinRadiusMm of
// the crotch. Empty when any of the landmarks is missing: a zone is unknown
// rather than empty.
constexpr double kSubmentalRadiusMm = 50, kAxillaryRadiusMm = 60, kGroinRadiusMm = 85;
constexpr std::uint8_t kLandmarkZoneSubmental = 1, kLandmarkZoneAxillary = 2, kLandmarkZoneGroin = 4;
std::vector<std::uint8_t> ZonesAroundLandmarks(const TriangleMesh& mesh, const SurfaceLandmarks& landmarks);

}  // namespace polescan
