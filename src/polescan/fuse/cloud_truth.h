// A fused cloud against a simulated capture's true surface (format/truth.md):
// how far the points lie from it, how much of it they cover, and how thick
// the surface is where views meet.
//
//   const TriangleMesh surface = ... subject.ply moved by the reference slot's world_from_subject;
//   const CloudTruthReport r = CompareCloudWithTruth(cloud, surface, {});
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "polescan/mesh/point_cloud.h"
#include "polescan/mesh/triangle_mesh.h"

namespace polescan {

struct CloudTruthOptions {
  double coverage_mm = 2;         // a true-surface sample is covered when a point lies this close
  double sample_area_mm2 = 4;     // one true-surface sample per this much area (deterministic)
  double max_distance_mm = 50;    // points farther from the surface count at this distance
  double seam_radius_mm = 2;      // layer thickness: points of another view this close (sideways) ...
  bool Check(std::string* why) const;
};

struct CloudTruthReport {
  std::int64_t points = 0;
  double mean_mm = 0, rms_mm = 0, p99_mm = 0, max_mm = 0;  // point to surface
  std::int64_t over_5mm = 0;
  std::vector<std::int64_t> over_5mm_per_view;  // by the points' view index (when the cloud has views)
  std::int64_t samples = 0;        // of the true surface
  double coverage = 0;             // fraction of samples covered
  // Per body part (the mesh's vertex labels; empty without labels): name, samples, coverage.
  struct Part {
    std::string name;
    std::int64_t samples = 0;
    double coverage = 0;
  };
  std::vector<Part> parts;
  // Per zone the scanner sees badly (the mesh's vertex_zones; a face is in a
  // zone when two of its vertices are): under the chin, armpits, groin.
  std::vector<Part> zones;
  // Where views meet: |offset along the normal| between a point and the
  // nearest point of another view within seam_radius_mm.
  std::int64_t seam_pairs = 0;
  double seam_median_mm = 0, seam_p95_mm = 0;
};

CloudTruthReport CompareCloudWithTruth(const PointCloud& cloud, const TriangleMesh& surface,
                                       const CloudTruthOptions& options);

// A simulated capture's true surface during time slot `slot`: the truth
// folder's subject.ply moved by that slot's world_from_subject (truth.json's
// sway; as it is when the truth has none).
TriangleMesh TrueSurfaceAtSlot(const std::string& truth_dir, int slot);
// That slot's world_from_subject (the identity when the truth has no sway).
Rigid3d TrueWorldFromSubjectAtSlot(const std::string& truth_dir, int slot);

// The reference slot a cloud or mesh polescan wrote records in its PLY
// header (format/cloud.md, "frame"); -1 when it records none.
int RecordedReferenceSlot(const std::string& ply_path);

// InputError naming the folder unless it holds polescan-acquire's subject.ply and truth.json.
void CheckTruthFolder(const std::string& truth_dir);

// The true surface in the frame of a cloud or mesh: the truth folder's
// subject at `reference_slot`, the slot the file records
// (RecordedReferenceSlot(ply_path)). Errors name the file when it records
// none (-1), or the truth folder when it is not one.
TriangleMesh TrueSurfaceFor(const std::string& truth_dir, const std::string& ply_path, int reference_slot);

}  // namespace polescan
